"""The plot of docs/linearisation.md from the CSV of the `eigenvalues` example.

Usage: python plot.py OUT_DIR/eigenvalues.csv docs/img/linearisation-eigenvalues.png
(matplotlib, Agg backend). Top row: the real parts of the eight eigenvalues over one
period (t/T) for the printed reading, open loop and the chapter-4 law with the exact and the
initial friction estimate, per robot. Bottom row: the closed-loop poles of the law (exact
estimate, both readings) in the complex plane.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"open": ("tab:gray", "open loop"), "law0": ("tab:red", "law 3.6, θ̂(0) of §4.1"),
         "law": ("tab:blue", "law 3.6, θ̂ = θ")}


def main(src: str, dst: str) -> None:
    # (robot, reading, loop) -> index -> list of (t, re, im)
    data: dict = defaultdict(lambda: defaultdict(list))
    with open(src, newline="") as f:
        for r in csv.DictReader(f):
            data[(r["robot"], r["reading"], r["loop"])][int(r["index"])].append(
                (float(r["t"]), float(r["re"]), float(r["im"])))
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for col, robot in enumerate(["1", "2"]):
        ax = axes[0][col]
        for loop, (color, label) in STYLE.items():
            series = data[(robot, "0.2rad/s", loop)]
            period = max(t for t, _, _ in series[0]) * 400 / 399
            for i, points in series.items():
                ax.plot([t / period for t, _, _ in points], [re for _, re, _ in points],
                        ".", ms=1.5, color=color, label=label if i == 0 else None)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel("t / T (0.2 rad/s reading, T = 31.4 s)")
        ax.set_ylabel("Re λ [1/s]")
        ax.set_title(f"robot {robot}: real parts along one period")
        ax.legend(markerscale=6, loc="lower left")
        ax = axes[1][col]
        for reading, marker in [("0.2rad/s", "o"), ("0.2Hz", "x")]:
            series = data[(robot, reading, "law")]
            pts = [p for points in series.values() for p in points]
            ax.plot([re for _, re, _ in pts], [im for _, _, im in pts], marker, ms=2,
                    mfc="none", label=f"law 3.6, θ̂ = θ, {reading}")
        ax.set_xscale("symlog", linthresh=1.0)
        ax.axvline(0.0, color="k", lw=0.5)
        ax.set_xlabel("Re λ [1/s]")
        ax.set_ylabel("Im λ [rad/s]")
        ax.set_title(f"robot {robot}: closed-loop poles (k = 0)")
        ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
