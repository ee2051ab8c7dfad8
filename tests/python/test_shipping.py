"""A sweep on Dask workers that share no file system with the client (tools/tuning/shipping.py).

A Dask scheduler and a worker are started as separate processes (`dask scheduler`,
`dask worker`, the venv's commands) in a temporary folder, with an environment that names
neither the repository nor the FMUs (no PYTHONPATH, no CFT_* variable but the worker's cache
folder). Before anything is shipped the worker cannot import the project's code. The client
ships the code (Client.upload_file), and a copy of the master binary and the FMUs that is
deleted right after shipping, so no path the client knows resolves to them any more. Then two
2 s cases of scenario (b) run on the worker, and their rows equal those of the same cases run
here with the repository's binary (the runs are deterministic).
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest

from tools.cftsync import paths
from tools.tuning import runner, shipping, sweep

CASES = [{"scenario": "scenarios/b-adaptation.toml", "variant": v, "duration": 2.0, "windows": [[1.0, 2.0]],
          "record_every": 200, "id": i} for i, v in enumerate(("non-adaptive", "adaptive"))]


def dask_command(name: str) -> list[str]:
    exe = pathlib.Path(sys.executable).with_name("dask")
    return [str(exe), name] if exe.is_file() else [sys.executable, "-m", "distributed.cli.dask_" + name]


@pytest.fixture
def remote(tmp_path):
    """(scheduler address, worker folder, cache folder) of a scheduler and one worker that
    run in tmp_path/away, away from the repository."""
    away, cache = tmp_path / "away", tmp_path / "cache"
    away.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH" and not k.startswith("CFT_")}
    env["CFT_CACHE_DIR"] = str(cache)
    sched_file = away / "scheduler.json"
    procs = [subprocess.Popen(dask_command("scheduler") + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                                          "--scheduler-file", str(sched_file)],
                              cwd=away, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert sched_file.is_file(), "the dask scheduler did not start"
        procs.append(subprocess.Popen(dask_command("worker") + ["--scheduler-file", str(sched_file), "--nworkers", "1",
                                                              "--nthreads", "1", "--no-dashboard",
                                                              "--local-directory", str(away / "local")],
                                      cwd=away, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
        yield json.loads(sched_file.read_text())["address"], away, cache
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_sweep_runs_on_a_worker_without_the_repository_binary_or_fmus(remote, cosim, fmu_dir, tmp_path):
    from dask.distributed import Client

    address, away, cache = remote
    here = [runner.run_case(c, cosim=cosim, fmus=str(fmu_dir)) for c in CASES]
    copy = tmp_path / "client-copy"
    (copy / "fmus").mkdir(parents=True)
    shutil.copy2(cosim, copy / "cft-cosim")
    for name in paths.FMU_FILES.values():
        shutil.copy2(fmu_dir / name, copy / "fmus" / name)

    with Client(address, timeout=60) as client:
        client.wait_for_workers(1, timeout=60)
        find_tools = "__import__('importlib.util').util.find_spec('tools') is None"
        assert list(client.run(eval, find_tools).values()) == [True], "the worker can import the code unshipped"
        assert [pathlib.Path(d).resolve() for d in client.run(os.getcwd).values()] == [away.resolve()]
        bundle = shipping.ship(client, copy / "cft-cosim", copy / "fmus")
        shutil.rmtree(copy)
        rows = sweep.run_cases(client, CASES, cosim=str(copy / "cft-cosim"), fmus=str(copy / "fmus"),
                               bundle=bundle)
        origin = list(client.run(eval, "__import__('tools').__file__").values())
    assert all(".zip" in o and str(paths.REPO) not in o for o in origin), origin
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    for a, b in zip(here, rows):
        for col in runner.index_columns([(1.0, 2.0)]) + list(runner.LIMITS):
            assert a[col] == b[col], (col, a[col], b[col])
    entries = [p for p in cache.iterdir() if not p.name.startswith(".")]
    assert len(entries) == 1 and (entries[0] / "cft-cosim").is_file(), list(cache.iterdir())
    assert sorted(p.name for p in (entries[0] / "fmus").iterdir()) == sorted(paths.FMU_FILES.values())
