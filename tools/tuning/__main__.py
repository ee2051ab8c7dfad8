"""Command line: `python -m tools.tuning {sweep,tune,plot,sensitivity,ssp} ...` from the repository root."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

from ..cftsync import paths
from . import plots, runner, sweep, tune


def _dask_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scheduler", help="tcp://host:port of a running Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    p.add_argument("--threads", type=int, default=1, help="threads per LocalCluster worker (default 1)")
    p.add_argument("--no-ship", action="store_true",
                   help="with --scheduler: the workers use the client's paths (a shared file system) instead of "
                        "receiving the code, the master and the FMUs through Dask")
    p.add_argument("--cosim", help=f"the Rust master (default $CFT_COSIM or {runner.default_cosim()})")
    p.add_argument("--fmus", help=f"folder of the .fmu files (default $CFT_FMU_DIR or {runner.default_fmus()})")


def ship(a: argparse.Namespace) -> bool:
    """Ship code, master and FMUs through Dask: with --scheduler, unless --no-ship."""
    return bool(a.scheduler) and not a.no_ship


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.tuning", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)

    p = sub.add_parser("sweep", help="evaluate a grid of cases")
    p.add_argument("--grid", required=True, help="grid file (TOML, see tools/tuning/sweep.py)")
    p.add_argument("--out", required=True, help="results table (CSV)")
    p.add_argument("--stability-map", help="also draw the stability map (PNG) over k and law")
    _dask_args(p)

    p = sub.add_parser("tune", help="search gains, then verify the best on a longer run")
    p.add_argument("--spec", required=True, help="tuning file (TOML, see tools/tuning/tune.py)")
    p.add_argument("--out", required=True, help="table of every evaluation (CSV)")
    p.add_argument("--verify-out", help="table of the verification runs (CSV)")
    p.add_argument("--summary", help="Markdown summary (also printed)")
    p.add_argument("--plot", help="error index against gains (PNG)")
    _dask_args(p)

    p = sub.add_parser("plot", help="plots of an existing results table")
    p.add_argument("--results", help="a results table (CSV)")
    p.add_argument("--stability-map", help="PNG: stability over k and law")
    p.add_argument("--gains", nargs="*", default=[], help="columns for an error-against-gains PNG")
    p.add_argument("--gains-plot", help="PNG: objective against --gains")
    p.add_argument("--spec", help="the tuning file of --results (marks the report's gains in --gains-plot)")
    p.add_argument("--signals", nargs="*", default=[], metavar="LABEL=CSV",
                   help="signals.csv files of runs to compare (with --compare-plot)")
    p.add_argument("--columns", nargs="*", default=["controller1.e[1]", "controller2.e[1]", "controller2.e_sync[1]"],
                   help="signals.csv columns to compare (default: e11, e22, e21)")
    p.add_argument("--compare-plot", help="PNG: |column| of the --signals runs over time")
    p.add_argument("--title", default="", help="title of --compare-plot")

    p = sub.add_parser("sensitivity", help="adaptation factors of scenario (b) against omega, Gamma, run length")
    p.add_argument("--out", default="docs/sensitivity/runs.csv", help="runs table (CSV, appended; done ids skipped)")
    p.add_argument("--keep", default="build/sensitivity", help="folder for the long runs' outputs")
    p.add_argument("--factors", default="docs/sensitivity/factors.csv", help="factor table (CSV)")
    p.add_argument("--plot", default="docs/img/sensitivity.png", help="figure (PNG)")
    p.add_argument("--no-run", action="store_true", help="only reduce an existing --out")
    _dask_args(p)

    p = sub.add_parser("ssp", help="build the SSP archive (systems/ssp + FMUs)")
    p.add_argument("--out", default=str(paths.REPO / "build" / "cft.ssp"))
    p.add_argument("--fmus", help=f"folder of the .fmu files (default {runner.default_fmus()})")
    p.add_argument("--sources", action="store_true",
                   help="first regenerate systems/ssp/*.ssd/*.ssv from scenarios/*.toml and the FMUs")

    a = ap.parse_args(argv)
    if a.cmd == "ssp":
        from . import ssp
        fmus = pathlib.Path(a.fmus) if a.fmus else runner.default_fmus()
        if a.sources:
            for path in ssp.write_sources(fmus):
                print(f"wrote {path}")
        print(f"wrote {ssp.pack(pathlib.Path(a.out), fmus)}")
        return 0
    if a.cmd == "plot":
        if a.compare_plot:
            runs = [tuple(s.split("=", 1)) for s in a.signals]
            plots.compare_signals(runs, a.columns, a.compare_plot, a.title)
        if not a.results:
            return 0
        rows = sweep.read_csv(a.results)
        if a.stability_map:
            plots.stability_map(rows, a.stability_map)
        if a.gains_plot:
            params = tune.parse_params(sweep.load_spec(a.spec)) if a.spec else []
            gains = a.gains or [p.name for p in params]
            plots.error_vs_gains(rows, gains, a.gains_plot,
                                 reference={p.name: p.reference for p in params if p.reference is not None})
        return 0

    started = time.monotonic()
    if a.cmd == "sensitivity":
        from . import sensitivity as sn
        out = pathlib.Path(a.out)
        if not a.no_run:
            with sweep.dask_client(a.scheduler, a.workers, a.threads) as client:
                sn.run(client, out, pathlib.Path(a.keep).resolve(), a.cosim, a.fmus,
                       sweep.progress(len(sn.plan())), ship(a))
        items = sn.factors(sn.read_runs(out))
        sn.write_factors(items, pathlib.Path(a.factors))
        sn.plot(items, pathlib.Path(a.plot))
        print(f"{len(items)} factor lines in {a.factors}, figure {a.plot} ({time.monotonic() - started:.0f} s)")
        return 0
    if a.cmd == "sweep":
        cases = sweep.expand_grid(sweep.load_spec(a.grid))
        with sweep.dask_client(a.scheduler, a.workers, a.threads) as client:
            rows = sweep.run_cases(client, cases, a.cosim, a.fmus, sweep.progress(len(cases)), ship(a))
        sweep.write_csv(rows, a.out)
        if a.stability_map:
            plots.stability_map(rows, a.stability_map)
        n = sum(r["stable"] for r in rows)
        print(f"{len(rows)} runs ({n} stable) in {time.monotonic() - started:.0f} s; table in {a.out}")
        return 0

    spec = sweep.load_spec(a.spec)
    total = int(spec.get("batch", 6)) * int(spec.get("generations", 6)) + 2
    report = sweep.progress(total)
    with sweep.dask_client(a.scheduler, a.workers, a.threads) as client:
        rows = tune.search(client, spec, a.cosim, a.fmus, report, ship(a))
        sweep.write_csv(rows, a.out)
        best = tune.best_row(rows)
        checked = ratios = None
        if best is not None and "verify" in spec:
            checked, ratios = tune.verify(client, spec, best, a.cosim, a.fmus, report, ship(a))
            if a.verify_out:
                sweep.write_csv(checked, a.verify_out)
    text = tune.summary(spec, rows, checked, ratios)
    text += f"\nWall time: {time.monotonic() - started:.0f} s.\n"
    if a.summary:
        pathlib.Path(a.summary).write_text(text)
    if a.plot:
        params = tune.parse_params(spec)
        plots.error_vs_gains(rows, [p.name for p in params], a.plot,
                             reference={p.name: p.reference for p in params if p.reference is not None})
    print(text)
    if best is not None:
        print(json.dumps({n: best[n] for n in [p.name for p in tune.parse_params(spec)]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
