"""One task of a sweep: one co-simulation by the Rust master (`cft-cosim run`) of a generated
scenario file in a temporary folder, reduced to one row of the results table.

The row holds the case's parameters, the master's verdict (`status`: ``ok``, ``discard`` when
a plant refused a step — the master stops with an error then —, ``error`` for anything
else, with the simulated time of the failure), the error indices of eq. 4.7 per window
(``e11@200-250`` … ``s2@200-250``: e11 = q1 − q_d of robot 1, e22 of robot 2, e21 = q2 − q1,
s1, s2, all for the scenario's index joint, q1 by default) as the master computes them at
every sample, and three signal checks read from signals.csv:

* ``s_max``: max |s_i| over all robots and all four joints in the last quarter of the run;
* ``e_max``: max |e_ii| (q_i − q_d) over all robots and all joints, the whole run;
* ``theta_ratio``: the largest factor by which an estimate θ̂_p moved away from its initial
  value (max over p of max(|θ̂/θ̂0|, |θ̂0/θ̂|), or inf if its sign flipped).

``stable`` is true when the run finished, every index is finite and none of the checks
exceeds its limit (:data:`LIMITS`): an exploding s or drifting θ̂ (section 4.1: "the error s
exploded and the friction parameters drift away") marks a run unstable even when the plant
integrated to the end.

A scenario of N ≠ 2 robots (``[robots]``, e.g. scenarios/e-ring-8.toml) has the master's
per-robot table instead: its index columns are ``robot<i>.<signal>@<window>`` for every robot
i and ``mean.<signal>@<window>`` (the master's mean over the robots), with the signals
:data:`ROBOT_SIGNALS`: e_ii (q_i − q_d), e_sync (eq. 4.6's sum over the neighbours), s_i and
d_i = q_i − q̄ (the distance to the mean position of all robots).
"""

from __future__ import annotations

import csv
import math
import pathlib
import re
import shutil
import subprocess
import tempfile
import time
from typing import Any

from ..cftsync import paths
from ..cftsync import scenario as sc

INDEX_SIGNALS = ("e11", "e22", "e21", "s1", "s2")
#: The per-robot signals of the master's N-robot table, in its column order, and the
#: master's heading of each (crates/cft-cosim/src/run.rs, ROBOT_SIGNALS).
ROBOT_SIGNALS = ("e_ii", "e_sync", "s_i", "d_i")
_ROBOT_HEADINGS = {"e_ii": "e_ii", "e_sync,i": "e_sync", "s_i": "s_i", "q_i − q̄": "d_i"}

#: Limits of the stability checks: |s| and |e| beyond several times the trajectory's
#: amplitudes (0.08-0.94 per coordinate, Table 4.1), or an estimate off by a factor of 10
#: (or of the wrong sign). Stable runs stay far below: the largest |s| seen in a finished,
#: non-drifting run was 0.052 (scenario (b) non-adaptive, i.e. frozen estimates, 1000 s).
LIMITS = {"s_max": 0.5, "e_max": 1.0, "theta_ratio": 10.0}
default_cosim = paths.cosim_binary
ensure_cosim = paths.ensure_cosim
default_fmus = paths.fmu_dir


def window_label(w: tuple[float, float]) -> str:
    return f"{w[0]:g}-{w[1]:g}"


def index_columns(windows: list[tuple[float, float]], robots: int = 2) -> list[str]:
    """The index columns of a run of `robots` robots over `windows` (see the module doc)."""
    if robots == 2:
        return [f"{s}@{window_label(w)}" for w in windows for s in INDEX_SIGNALS]
    who = [f"robot{i}" for i in range(1, robots + 1)] + ["mean"]
    return [f"{r}.{s}@{window_label(w)}" for w in windows for r in who for s in ROBOT_SIGNALS]


def robot_count(text: str) -> int:
    """The number of robots of a scenario file's text (one run: no variant)."""
    return sc.loads(text).robots()["count"]


def case_windows(base: sc.Scenario, duration: float, windows: list | None) -> list[tuple[float, float]]:
    """The case's windows, or the scenario's cut to the duration (as `--duration` does)."""
    if windows is not None:
        return [(float(a), float(b)) for a, b in windows]
    return [(a, min(b, duration)) for a, b in base.windows if a < duration]


def build_scenario(case: dict[str, Any]) -> tuple[str, str, list[tuple[float, float]]]:
    """(scenario name, TOML text, windows) of a case dict (see :func:`run_case`): the case's
    own ``toml`` if it has one (written by :func:`prepare` where the scenario files are)."""
    if "toml" in case:
        name, text, windows = case["toml"]
        return name, text, [(float(a), float(b)) for a, b in windows]
    base = sc.load(paths.from_root(case["scenario"]))
    duration = float(case.get("duration") or base.duration)
    windows = case_windows(base, duration, case.get("windows"))
    values = base.variant(case.get("variant"))
    sc.apply_overrides(values, case.get("params", {}))
    name = f"case{int(case.get('id', 0))}"
    text = sc.to_toml(name, f"{base.name} {case.get('variant') or ''} {case.get('params', {})}",
                      duration, base.step, int(case.get("record_every") or base.record_every),
                      base.index_joint, windows, values, base.robots(case.get("variant")))
    return name, text, windows


def prepare(case: dict[str, Any]) -> dict[str, Any]:
    """A copy of `case` that carries its scenario file's text (``toml``), so that the worker
    that runs it needs no scenario file: built on the client, where the repository is."""
    return {**case, "toml": build_scenario(case)}


_FAIL = re.compile(r"at t = ([0-9.eE+-]+) s: (\S+): (.*)")


def parse_indices(md: str) -> dict[str, list[float]]:
    """The rows of a two-robot indices.md: run name -> the index values, windows in order."""
    out: dict[str, list[float]] = {}
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 + len(INDEX_SIGNALS) or cells[0] in ("run",) or cells[0].startswith(("ratio", "-")):
            continue
        try:
            vals = [float(c) for c in cells[2:]]
        except ValueError:
            continue
        out.setdefault(cells[0], []).extend(vals)
    return out


def parse_robot_indices(md: str) -> dict[str, dict[str, float]]:
    """The rows of an N-robot indices.md (header ``| run | window [s] | robot | e_ii (q1) |
    …``, one row per run, window and robot, and a ``mean`` row): run name -> {column:
    value}, the columns of :func:`index_columns`. The master's window "A–B" becomes the label
    of (A, B), so the columns are those of the case's windows."""
    lines = [line.strip() for line in md.splitlines() if line.strip().startswith("|")]
    if not lines:
        return {}
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    if head[:3] != ["run", "window [s]", "robot"]:
        raise ValueError(f"indices.md: not an N-robot table: {lines[0]}")
    signals = [_ROBOT_HEADINGS[re.sub(r" \(q[0-9]\)$", "", h)] for h in head[3:]]
    out: dict[str, dict[str, float]] = {}
    for line in lines[1:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0].startswith("-"):
            continue
        run, window, robot, values = cells[0], cells[1], cells[2], cells[3:]
        a, b = (float(x) for x in window.split("–"))
        who = "mean" if robot == "mean" else f"robot{int(robot)}"
        row = out.setdefault(run, {})
        for name, v in zip(signals, values, strict=True):
            row[f"{who}.{name}@{window_label((a, b))}"] = float(v)
    return out


def signal_checks(csv_path: pathlib.Path) -> dict[str, float]:
    """s_max, e_max and theta_ratio (see the module doc) from a run's signals.csv."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], [[float(x) for x in r] for r in rows[1:] if r]
    col = {n: i for i, n in enumerate(head)}
    t_end = data[-1][0]
    tail = [r for r in data if r[0] >= 0.75 * t_end] or data[-1:]
    s_cols = [i for n, i in col.items() if re.fullmatch(r"controller[0-9]+\.s\[[1-4]\]", n)]
    e_cols = [i for n, i in col.items() if re.fullmatch(r"controller[0-9]+\.e\[[1-4]\]", n)]
    th_cols = [i for n, i in col.items() if ".theta_hat[" in n]
    s_max = max(abs(r[c]) for r in tail for c in s_cols)
    e_max = max(abs(r[c]) for r in data for c in e_cols)
    ratio = 1.0
    for c in th_cols:
        th0 = data[0][c]
        for r in data:
            v = r[c]
            if not math.isfinite(v) or (th0 != 0 and v / th0 <= 0):
                ratio = math.inf
                break
            if th0 != 0:
                ratio = max(ratio, abs(v / th0), abs(th0 / v))
    return {"s_max": s_max, "e_max": e_max, "theta_ratio": ratio}


def run_case(case: dict[str, Any], cosim: str | None = None, fmus: str | None = None,
             timeout: float = 3600.0, keep: str | None = None) -> dict[str, Any]:
    """Run one case and return its row.

    `case`: ``scenario`` (path, relative to the repository root or absolute), ``variant``
    (a variant name of the scenario, or None for the base), ``duration`` (s, default the
    scenario's), ``windows`` (list of [from, to], default the scenario's cut to the
    duration), ``params`` (overrides, see tools.cftsync.scenario), ``record_every``,
    ``id``, ``keep`` (as the argument), ``toml`` (see :func:`prepare`). `keep`: a folder to copy the run's output to
    (signals.csv, plots).
    """
    keep = keep if keep is not None else case.get("keep")
    cosim = str(cosim or default_cosim())
    fmus = str(fmus or default_fmus())
    name, text, windows = build_scenario(case)
    robots = robot_count(text)
    row: dict[str, Any] = {"id": case.get("id", 0), "scenario": case["scenario"],
                           "variant": case.get("variant") or "", **case.get("params", {})}
    cols = index_columns(windows, robots)
    with tempfile.TemporaryDirectory(prefix="cft_tune_") as tmp:
        path = pathlib.Path(tmp) / f"{name}.toml"
        path.write_text(text)
        started = time.monotonic()
        proc = subprocess.run([cosim, "run", str(path), "--fmus", fmus, "--out", tmp],
                              capture_output=True, text=True, timeout=timeout)
        row["wall_s"] = round(time.monotonic() - started, 3)
        out = pathlib.Path(tmp) / name
        if proc.returncode == 0:
            row["status"], row["fail_time"], row["message"] = "ok", math.nan, ""
            md = (out / "indices.md").read_text()
            if robots == 2:
                values = parse_indices(md).get(name, [])
                if len(values) != len(cols):
                    raise RuntimeError(f"{name}: expected {len(cols)} indices, got {values}")
                row.update(zip(cols, values))
            else:
                table = parse_robot_indices(md).get(name, {})
                if sorted(table) != sorted(cols):
                    raise RuntimeError(f"{name}: expected the indices {cols}, got {sorted(table)}")
                row.update((c, table[c]) for c in cols)
            row.update(signal_checks(out / name / "signals.csv"))
        else:
            err = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit {proc.returncode}"
            m = _FAIL.search(err)
            row["status"] = "discard" if "Discard" in err else "error"
            row["fail_time"] = float(m.group(1)) if m else math.nan
            row["message"] = err
            row.update({c: math.nan for c in cols})
            row.update({k: math.nan for k in LIMITS})
        if keep is not None:
            shutil.copytree(tmp, keep, dirs_exist_ok=True)
    row["stable"] = is_stable(row, cols)
    return row


def is_stable(row: dict[str, Any], cols: list[str]) -> bool:
    if row["status"] != "ok":
        return False
    if not all(math.isfinite(row[c]) for c in cols):
        return False
    return all(row[k] <= limit for k, limit in LIMITS.items())


def run_case_shipped(case: dict[str, Any], bundle: Any, timeout: float = 3600.0) -> dict[str, Any]:
    """run_case with the binary and FMUs of a shipped bundle (tools.tuning.shipping), unpacked
    into this worker's cache on first use: for workers that share no file system with the client."""
    from . import shipping

    cosim, fmus = shipping.unpack(bundle)
    return run_case(case, cosim=cosim, fmus=fmus, timeout=timeout)
