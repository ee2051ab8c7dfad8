"""PNG plots of results tables (matplotlib, Agg backend).

* :func:`stability_map`: stable / unstable over k and the control law, with the error index
  of s over the last window against k (section 4.1's k boundary): s1 + s2 for two robots,
  the mean over the robots of s_i for N;
* :func:`error_vs_gains`: the objective (or one index) of every run against each tuned gain.
"""

from __future__ import annotations

import math
import pathlib
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LAW_NAMES = {1: "law 1: chapter 3 (3.6, 3.15)", 2: "law 2: 5.6/5.7", 3: "law 3: 5.8",
             4: "law 4: q''_d (5.10, 5.11)", 5: "law 5: 5.8 + 5.10"}


def _last_window_cols(rows: list[dict[str, Any]], signal: str) -> str:
    cols = [c for c in rows[0] if c.startswith(signal + "@")]
    if not cols:
        raise ValueError(f"no {signal}@window column in the table")
    return max(cols, key=lambda c: float(c.split("@")[1].split("-")[1]))


def stability_map(rows: list[dict[str, Any]], path: str | pathlib.Path, k_key: str = "k",
                  law_key: str = "law") -> None:
    laws = sorted({int(r[law_key]) for r in rows})
    if any(c.startswith("s1@") for c in rows[0]):
        cols, label = [_last_window_cols(rows, "s1"), _last_window_cols(rows, "s2")], "s1 + s2"
    else:
        cols, label = [_last_window_cols(rows, "mean.s_i")], "mean s_i"
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True,
                                   gridspec_kw={"height_ratios": [1, 2]})
    for i, law in enumerate(laws):
        sub = sorted((r for r in rows if int(r[law_key]) == law), key=lambda r: float(r[k_key]))
        ks = [float(r[k_key]) for r in sub]
        ok = [r["stable"] for r in sub]
        ax0.scatter([k for k, s in zip(ks, ok) if s], [i] * sum(ok), marker="o", color="tab:green",
                    label="stable" if i == 0 else None)
        ax0.scatter([k for k, s in zip(ks, ok) if not s], [i] * (len(ok) - sum(ok)), marker="x",
                    color="tab:red", label="unstable" if i == 0 else None)
        vals = [sum(r[c] for c in cols) if r["stable"] else math.nan for r in sub]
        ax1.semilogy(ks, vals, "o-", label=LAW_NAMES.get(law, f"law {law}"))
        unstable = [k for k, s in zip(ks, ok) if not s]
        if unstable:
            first = min(unstable)
            below = [k for k, s in zip(ks, ok) if s and k < first]
            ax1.axvline(first, color=f"C{i}", ls=":", lw=1)
            text = f"law {law}: unstable from k = {first:g}" + (f" (stable at {max(below):g})" if below else "")
            ax1.annotate(text, (first, 0.5), xycoords=("data", "axes fraction"), xytext=(6, 0),
                         textcoords="offset points", color=f"C{i}", fontsize=8, rotation=90, va="center")
    ax0.set_yticks(range(len(laws)), [LAW_NAMES.get(lw, f"law {lw}") for lw in laws])
    ax0.set_ylim(-0.6, len(laws) - 0.4)
    ax0.legend(loc="center left", fontsize=8)
    ax0.set_title("Stability over constant k (section 4.1)")
    ax1.set_xlabel("k")
    ax1.set_ylabel(f"index {label} over {cols[0].split('@')[1]} s [m²]")
    ax1.legend(fontsize=8)
    ax1.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def error_vs_gains(rows: list[dict[str, Any]], gains: list[str], path: str | pathlib.Path,
                   value: str = "objective", reference: dict[str, float] | None = None) -> None:
    """`value` of every run against each gain; `reference`: gain values to mark (the report's)."""
    from matplotlib.ticker import NullFormatter

    n = len(gains)
    cols = min(n, 3)
    nrows = math.ceil(n / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.4 * nrows), squeeze=False,
                             layout="constrained")
    finite = [r for r in rows if isinstance(r.get(value), float) and math.isfinite(r[value])]
    base = [r for r in rows if r.get("role") == "baseline"]
    top = max((r[value] for r in finite), default=1.0)
    for ax, g in zip(axes.flat, gains):
        pts = [r for r in finite if isinstance(r.get(g), float)]
        sc = ax.scatter([r[g] for r in pts], [r[value] for r in pts],
                        c=[r.get("generation", 0) for r in pts], cmap="viridis", s=18)
        bad = [r for r in rows if isinstance(r.get(g), float) and not (isinstance(r.get(value), float)
                                                                       and math.isfinite(r[value]))]
        ax.scatter([r[g] for r in bad], [top * 2] * len(bad), marker="x", color="tab:red", s=18,
                   label="unstable")
        if base and math.isfinite(base[0][value]):
            ax.axhline(base[0][value], color="k", ls="--", lw=1, label="report's gains")
        if reference and g in reference:
            ax.axvline(reference[g], color="k", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(g)
        ax.set_ylabel(value)
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.colorbar(sc, ax=axes, label="generation", shrink=0.8)
    fig.suptitle("Error index against gains" + (" (dotted: the report's value)" if reference else ""))
    fig.savefig(path, dpi=80)
    plt.close(fig)


SIGNAL_NAMES = {"controller1.e[1]": "e11 = q1,1 - qd [m]", "controller2.e[1]": "e22 = q2,1 - qd [m]",
                "controller2.e_sync[1]": "e21 = q2,1 - q1,1 [m]", "controller1.s[1]": "s1 [m]",
                "controller2.s[1]": "s2 [m]"}


def compare_signals(runs: list[tuple[str, str | pathlib.Path]], columns: list[str],
                    path: str | pathlib.Path, title: str = "") -> None:
    """|signal| of several runs (signals.csv files of the Rust master) over time, log scale,
    one panel per column."""
    import csv

    data = []
    for label, csv_path in runs:
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
        head = rows[0]
        idx = {n: i for i, n in enumerate(head)}
        missing = [c for c in columns if c not in idx]
        if missing:
            raise KeyError(f"{csv_path}: no column {missing}")
        values = [[float(x) for x in r] for r in rows[1:] if r]
        data.append((label, [r[0] for r in values], {c: [abs(r[idx[c]]) for r in values] for c in columns}))
    fig, axes = plt.subplots(len(columns), 1, figsize=(8, 2.2 * len(columns)), sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], columns):
        for label, t, cols in data:
            ax.semilogy(t, [max(v, 1e-12) for v in cols[c]], lw=0.8, label=label)
        ax.set_ylabel(f"|{SIGNAL_NAMES.get(c, c)}|", fontsize=8)
        ax.grid(True, which="major", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
