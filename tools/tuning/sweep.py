"""Sweeps: a grid file expanded to cases, run on Dask, one row per case in a CSV table.

A grid file (TOML)::

    scenario = "scenarios/b-adaptation.toml"   # relative to the repository root
    variant = "adaptive"                       # optional; default: the base setup
    duration = 60.0                            # optional; default: the scenario's
    windows = [[30.0, 60.0]]                   # optional; default: the scenario's, cut
    record_every = 200                         # optional

    [grid]                 # the cartesian product of these lists (names: tools.cftsync.scenario)
    law = [1, 4]
    k = [0.0, 0.5, 1.0]
    variant = ["adaptive", "non-adaptive"]     # a variant axis is allowed too

    [fixed]                # put on every case
    "Kd[1]" = 60.0

Each case is one `cft-cosim run` (tools.tuning.runner.run_case) submitted to a Dask
scheduler: a LocalCluster (default 2 workers with 1 thread each, processes) or a running
scheduler (``tcp://host:port``). The client writes every case's scenario file itself
(runner.prepare), so the workers never read scenarios/. With ``ship=True`` (the command
line's default with ``--scheduler``) the code, the master binary and the FMUs are shipped
through Dask (tools.tuning.shipping): the workers need neither this repository nor the
files at the client's paths, only the Python packages of tests/python/requirements.txt.
Without it (a LocalCluster, or ``--no-ship``) they use the client's paths.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import math
import pathlib
import sys
import tomllib
from typing import Any, Callable, Iterable, Iterator

from . import runner

CASE_KEYS = ("scenario", "variant", "duration", "windows", "record_every")


def load_spec(path: str | pathlib.Path) -> dict[str, Any]:
    with open(path, "rb") as f:
        return tomllib.load(f)


def expand_grid(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """The cases of a grid spec (see the module doc), numbered from 0 in product order."""
    unknown = set(spec) - {*CASE_KEYS, "grid", "fixed"}
    if unknown:
        raise ValueError(f"grid file: unknown keys {sorted(unknown)}")
    if "scenario" not in spec:
        raise ValueError("grid file: `scenario` is required")
    grid = spec.get("grid", {})
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"grid axis {name!r} must be a non-empty list, got {values!r}")
    names = list(grid)
    cases = []
    for i, combo in enumerate(itertools.product(*(grid[n] for n in names))):
        params = dict(spec.get("fixed", {}))
        params.update(zip(names, combo))
        case = {k: spec[k] for k in CASE_KEYS if k in spec}
        if "variant" in params:
            case["variant"] = params.pop("variant")
        case.update(id=i, params=params)
        cases.append(case)
    return cases


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int = 2, threads: int = 1) -> Iterator[Any]:
    """A dask.distributed Client: on `scheduler` if given, else on a new LocalCluster."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    with LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        yield client


def run_cases(client: Any, cases: list[dict[str, Any]], cosim: str | None = None,
              fmus: str | None = None, on_row: Callable[[dict[str, Any]], None] | None = None,
              ship: bool = False, bundle: Any = None) -> list[dict[str, Any]]:
    """Run every case as one Dask task; rows in case order. `on_row` sees each as it lands.
    `ship`: send the code, binary and FMUs through Dask (see the module doc); `bundle`: a
    bundle already shipped (the Future of tools.tuning.shipping.ship), implies `ship`."""
    from dask.distributed import as_completed

    cosim = str(pathlib.Path(cosim or runner.default_cosim()).resolve())
    fmus = str(pathlib.Path(fmus or runner.default_fmus()).resolve())
    prepared = [runner.prepare(c) for c in cases]
    keys = [f"cft-case-{c['id']}-{id(cases)}" for c in cases]
    if ship and bundle is None:
        from . import shipping

        bundle = shipping.ship(client, cosim, fmus)
    if bundle is not None:
        futures = client.map(runner.run_case_shipped, prepared, bundle=bundle, pure=False, key=keys)
    else:
        futures = client.map(runner.run_case, prepared, cosim=cosim, fmus=fmus, pure=False, key=keys)
    rows = []
    for fut in as_completed(futures):
        row = fut.result()
        rows.append(row)
        if on_row is not None:
            on_row(row)
    return sorted(rows, key=lambda r: r["id"])


def columns(rows: Iterable[dict[str, Any]]) -> list[str]:
    """Table columns: id, case description, parameters, verdict, indices, checks, stable."""
    first = ["id", "scenario", "variant"]
    verdict = ["status", "fail_time", "stable", "wall_s"]
    checks = list(runner.LIMITS)
    seen: list[str] = []
    for r in rows:
        seen += [k for k in r if k not in seen]
    indices = [c for c in seen if "@" in c]
    rest = [c for c in seen if c not in {*first, *verdict, *checks, *indices, "message"}]
    return first + rest + verdict + indices + checks + ["message"]


def _cell(v: Any) -> Any:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(v, list):
        return repr(v)
    return v


def write_csv(rows: list[dict[str, Any]], path: str | pathlib.Path) -> None:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: _cell(r.get(c, "")) for c in cols})


def read_csv(path: str | pathlib.Path) -> list[dict[str, Any]]:
    """Rows of a results table, numbers as floats (ints for id), `stable` as bool."""
    def conv(k: str, v: str) -> Any:
        if k == "stable":
            return v == "True"
        if k == "id":
            return int(v)
        try:
            return float(v)
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: conv(k, v) for k, v in r.items()} for r in csv.DictReader(f)]


def progress(total: int) -> Callable[[dict[str, Any]], None]:
    done = [0]

    def report(row: dict[str, Any]) -> None:
        done[0] += 1
        print(f"[{done[0]}/{total}] case {row['id']}: {row['status']}, stable={row['stable']}, "
              f"{row['wall_s']:.1f} s", file=sys.stderr, flush=True)
    return report
