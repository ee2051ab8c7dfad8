"""Automatic gain tuning: a batch (1+λ) evolution strategy on Dask, then a verification run.

The search works in the unit cube of the tuned parameters (log-scaled where `log = true`):

* generation 0 evaluates the baseline — the scenario as written, i.e. the report's gains
  (eqs. 4.3-4.5) — and `batch − 1` points drawn uniformly in the cube;
* each later generation draws `batch` points around the best point so far, N(best, σ²) per
  coordinate clipped to the cube, σ = `sigma` × `shrink`^(g − 1).

All points of a generation run in parallel (one Dask task each). The objective of a run is
the sum of the chosen error indices (eq. 4.7) over the *last* window, or +inf if the run is
not stable (see tools.tuning.runner). Afterwards the baseline and the best point are run
again on the verification settings (a longer run) and compared index by index:
ratio = baseline / tuned, so a ratio above 1 means the tuned gains are better.

A tuning file (TOML)::

    scenario = "scenarios/b-adaptation.toml"
    variant = "adaptive"
    duration = 250.0
    windows = [[200.0, 250.0]]
    objective = ["e11", "e22", "e21"]   # summed over the last window; N robots: e.g. "mean.d_i"
    batch = 6
    generations = 7
    sigma = 0.25
    shrink = 0.7
    seed = 1

    [params."Kp[1]"]                    # any override name of tools.cftsync.scenario
    low = 300.0
    high = 10000.0
    log = true
    reference = 1000.0                  # optional: the baseline's value, marked in plots

    [fixed]                             # put on every run, the baseline included
    [verify]
    duration = 1000.0
    windows = [[950.0, 1000.0]]
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass
from typing import Any, Callable

from . import runner, sweep

INDEX_SIGNALS = runner.INDEX_SIGNALS
#: An objective name of an N-robot scenario: robot<i>.<signal> or mean.<signal>.
_ROBOT_OBJECTIVE = re.compile(r"(robot[1-9][0-9]*|mean)\.(" + "|".join(runner.ROBOT_SIGNALS) + ")")


@dataclass
class Param:
    name: str
    low: float
    high: float
    log: bool = True
    #: The value the baseline uses (for plots only; the baseline run sets nothing).
    reference: float | None = None

    def value(self, u: float) -> float:
        u = min(1.0, max(0.0, u))
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)


def parse_params(spec: dict[str, Any]) -> list[Param]:
    params = []
    for name, p in spec.get("params", {}).items():
        ref = p.get("reference")
        par = Param(name, float(p["low"]), float(p["high"]), bool(p.get("log", True)),
                    None if ref is None else float(ref))
        if not par.low < par.high or (par.log and par.low <= 0):
            raise ValueError(f"parameter {name}: need 0 < low < high for a log scale, low < high otherwise")
        params.append(par)
    if not params:
        raise ValueError("tuning file: no [params.*] to tune")
    return params


def last_window(spec: dict[str, Any]) -> str:
    w = spec.get("windows")
    if not w:
        raise ValueError("tuning file: `windows` is required (the objective uses the last one)")
    return runner.window_label((float(w[-1][0]), float(w[-1][1])))


def objective(row: dict[str, Any], signals: list[str], window: str) -> float:
    if not row["stable"]:
        return math.inf
    return sum(row[f"{s}@{window}"] for s in signals)


def case(spec: dict[str, Any], cid: int, params: dict[str, Any], **over: Any) -> dict[str, Any]:
    c = {k: spec[k] for k in sweep.CASE_KEYS if k in spec}
    c.update(over)
    c["id"] = cid
    c["params"] = {**spec.get("fixed", {}), **params}
    return c


def search(client: Any, spec: dict[str, Any], cosim: str | None = None, fmus: str | None = None,
           on_row: Callable[[dict[str, Any]], None] | None = None, ship: bool = False) -> list[dict[str, Any]]:
    """Every evaluation of the search, with `generation`, `role` and `objective` columns."""
    params = parse_params(spec)
    signals = list(spec.get("objective", ["e11", "e22", "e21"]))
    if not all(s in INDEX_SIGNALS or _ROBOT_OBJECTIVE.fullmatch(s) for s in signals):
        raise ValueError(f"objective: expected names of {INDEX_SIGNALS} (two robots) or "
                         f"robot<i>.<signal> / mean.<signal> with a signal of {runner.ROBOT_SIGNALS} "
                         f"(N robots), got {signals}")
    window = last_window(spec)
    batch = int(spec.get("batch", 6))
    generations = int(spec.get("generations", 6))
    sigma, shrink = float(spec.get("sigma", 0.25)), float(spec.get("shrink", 0.7))
    rng = random.Random(int(spec.get("seed", 1)))

    rows: list[dict[str, Any]] = []
    best_u: list[float] | None = None
    best_obj = math.inf
    for g in range(generations):
        points: list[tuple[str, list[float] | None]] = []
        if g == 0:
            points.append(("baseline", None))
            points += [("random", [rng.random() for _ in params]) for _ in range(batch - 1)]
        else:
            centre = best_u if best_u is not None else [0.5] * len(params)
            s = sigma * shrink ** (g - 1)
            points += [("local", [min(1.0, max(0.0, rng.gauss(c, s))) for c in centre]) for _ in range(batch)]
        cases = []
        for role, u in points:
            values = {} if u is None else {p.name: p.value(x) for p, x in zip(params, u)}
            cases.append(case(spec, len(rows) + len(cases), values))
        results = sweep.run_cases(client, cases, cosim, fmus, on_row, ship)
        for (role, u), row in zip(points, results):
            row["generation"], row["role"] = g, role
            row["objective"] = objective(row, signals, window)
            if u is not None and row["objective"] < best_obj:
                best_obj, best_u = row["objective"], u
            rows.append(row)
    return rows


def best_row(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    cands = [r for r in rows if r["role"] != "baseline" and math.isfinite(r["objective"])]
    return min(cands, key=lambda r: r["objective"]) if cands else None


def verify(client: Any, spec: dict[str, Any], best: dict[str, Any], cosim: str | None = None,
           fmus: str | None = None, on_row: Callable[[dict[str, Any]], None] | None = None,
           ship: bool = False) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Baseline and `best` on the [verify] settings: (their two rows, baseline/tuned per index)."""
    names = [p.name for p in parse_params(spec)]
    over = {k: v for k, v in spec.get("verify", {}).items() if k in sweep.CASE_KEYS}
    tuned = {n: best[n] for n in names}
    rows = sweep.run_cases(client, [case(spec, 0, {}, **over), case(spec, 1, tuned, **over)], cosim, fmus, on_row,
                           ship)
    rows[0]["role"], rows[1]["role"] = "baseline", "tuned"
    ratios = {}
    for col in [c for c in rows[0] if "@" in c]:
        a, b = rows[0][col], rows[1][col]
        ratios[col] = a / b if b and math.isfinite(a) and math.isfinite(b) else math.nan
    return rows, ratios


def summary(spec: dict[str, Any], rows: list[dict[str, Any]], checked: list[dict[str, Any]] | None,
            ratios: dict[str, float] | None) -> str:
    """A Markdown report of a tuning run."""
    names = [p.name for p in parse_params(spec)]
    signals = list(spec.get("objective", ["e11", "e22", "e21"]))
    base = next(r for r in rows if r["role"] == "baseline")
    best = best_row(rows)
    n_unstable = sum(1 for r in rows if not r["stable"])
    out = [f"# Tuning of {spec['scenario']} ({spec.get('variant') or 'base'})", "",
           f"Search: {len(rows)} runs of {spec.get('duration')} s ({n_unstable} unstable), objective "
           f"{' + '.join(signals)} over {last_window(spec)} s.", "",
           f"- baseline (the report's gains): objective {base['objective']:.4e}"]
    if best is None:
        out.append("- no stable proposal")
        return "\n".join(out) + "\n"
    out.append(f"- best (run {best['id']}, generation {best['generation']}): objective {best['objective']:.4e}, "
               f"ratio baseline/best {base['objective'] / best['objective']:.3g}")
    out += ["", "| parameter | tuned |", "|---|---|"] + [f"| {n} | {best[n]:.4g} |" for n in names]
    if checked and ratios is not None:
        v = spec.get("verify", {})
        out += ["", f"Verification: {v.get('duration', spec.get('duration'))} s runs.", "",
                "| index | baseline | tuned | baseline / tuned |", "|---|---|---|---|"]
        out += [f"| {c} | {checked[0][c]:.4e} | {checked[1][c]:.4e} | {ratios[c]:.3g} |" for c in ratios]
        out.append("")
        out.append(f"stable: baseline {checked[0]['stable']}, tuned {checked[1]['stable']}")
    return "\n".join(out) + "\n"
