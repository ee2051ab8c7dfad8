"""The Rust master's output, read back: `<out>/<scenario>/<run>/signals.csv` (a `time` column,
then one column per recorded "instance.variable"), and the error index of eq. 4.7 from it.

The master computes its own indices at every 0.5 ms sample; from a CSV recorded every
`record_every` samples the index is the mean of e² over the recorded samples in [t1, t2),
which approximates the integral of eq. 4.7 as long as the recording resolves the error's
motion (the index signals of the report's scenarios move at 0.03–0.4 Hz).
"""

from __future__ import annotations

import csv
import os
import pathlib

import numpy as np

#: The report's error-table signals for joint j (e11 = q1 − q_d of robot 1, e22 of robot 2,
#: e21 = robot 2's e_sync = q2 − q1, s1, s2), as signals.csv columns.
def index_columns(j: int = 1) -> dict[str, str]:
    return {"e11": f"controller1.e[{j}]", "e22": f"controller2.e[{j}]",
            "e21": f"controller2.e_sync[{j}]", "s1": f"controller1.s[{j}]", "s2": f"controller2.s[{j}]"}


def signals_csv(out: str | os.PathLike, scenario: str, run: str) -> pathlib.Path:
    """Where the master writes a run's signals: <out>/<scenario>/<run>/signals.csv."""
    return pathlib.Path(out) / scenario / run / "signals.csv"


def read(path: str | os.PathLike, columns: list[str] | None = None) -> dict[str, np.ndarray]:
    """The `time` column and `columns` (default: all) of a signals.csv, as arrays."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        head = next(reader)
        want = ["time", *(columns if columns is not None else head[1:])]
        missing = [c for c in want if c not in head]
        if missing:
            raise KeyError(f"{path}: no column {missing}")
        idx = [head.index(c) for c in want]
        data = np.array([[float(r[i]) for i in idx] for r in reader if r], dtype=float).reshape(-1, len(want))
    return {c: data[:, k] for k, c in enumerate(want)}


def error_index(time: np.ndarray, e: np.ndarray, window: tuple[float, float]) -> float:
    """Eq. 4.7 over [t1, t2) from recorded samples: the mean of e² over those in the window."""
    t1, t2 = window
    inside = (time >= t1) & (time < t2)
    if not inside.any():
        raise ValueError(f"no sample in the window [{t1}, {t2})")
    return float(np.mean(e[inside] ** 2))


def error_indices(path: str | os.PathLike, window: tuple[float, float], j: int = 1) -> dict[str, float]:
    """e11, e22, e21, s1, s2 over `window` from a run's signals.csv."""
    cols = index_columns(j)
    sig = read(path, list(cols.values()))
    return {k: error_index(sig["time"], sig[c], window) for k, c in cols.items()}
