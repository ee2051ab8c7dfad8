"""A sweep over an N-robot scenario (tools/tuning): four robots, the ring and all-to-all
topologies (variants) and a constant k of 0 or 0.3, four 4 s runs on a Dask LocalCluster
(2 workers). The rows must hold, for every robot and for the mean, exactly the indices the
master wrote in its own indices.md (read here cell by cell, kept with each run's output), the
signal checks must cover every robot's controller, and the numbers must behave as the
physics says: without coupling the topology changes nothing but e_sync (the sum over more
neighbours), and k = 0.3 pulls the robots towards their mean. And the tuner takes an N-robot
objective (mean.d_i) on a tiny search over k.
"""

from __future__ import annotations

import csv
import math
import pathlib

import pytest

from tools.tuning import plots, runner, sweep, tune

N = 4
WINDOW = "2-4"

#: Four robots alternating between the Table B.1 parameter sets, q1's linear friction
#: estimates frozen (joint_mode 2) with a different error per robot, so that they disagree
#: by themselves; exact positions.
SCENARIO = """
name = "ring-4"
description = "4 robots, frozen friction errors of +50 %, -50 %, -20 %, +20 %"
duration = 4.0
record_every = 100

[robots]
count = 4
topology = "ring"

[[window]]
from = 2.0
to = 4.0

[plant]
"encoder_resolution[1]" = 0.0
"encoder_resolution[2]" = 0.0
"encoder_resolution[3]" = 0.0
"encoder_resolution[4]" = 0.0

[controller]
"joint_mode[1]" = 2
""" + "".join(
    f"""
[plant{i}]
robot = {1 + (i + 1) % 2}

[controller{i}]
robot = {1 + (i + 1) % 2}
"theta_rel_error[1]" = {e}
"theta_rel_error[5]" = {e}
"theta_rel_error[9]" = {e}
"""
    for i, e in enumerate([0.5, -0.5, -0.2, 0.2], start=1)
) + """
[[variant]]
name = "ring"

[[variant]]
name = "all-to-all"
robots = { topology = "all-to-all" }
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory, cosim, fmu_dir) -> tuple[list[dict], pathlib.Path]:
    """(rows as read back from the results CSV, folder of the kept run outputs)."""
    tmp = tmp_path_factory.mktemp("sweep_robots")
    (tmp / "ring-4.toml").write_text(SCENARIO)
    cases = sweep.expand_grid({"scenario": str(tmp / "ring-4.toml"), "record_every": 100,
                               "fixed": {"law": 1},
                               "grid": {"variant": ["ring", "all-to-all"], "k": [0.0, 0.3]}})
    for c in cases:
        c["keep"] = str(tmp / "kept" / f"case{c['id']}")
    with sweep.dask_client(workers=2, threads=1) as client:
        rows = sweep.run_cases(client, cases, cosim, str(fmu_dir))
    sweep.write_csv(rows, tmp / "results.csv")
    return sweep.read_csv(tmp / "results.csv"), tmp / "kept"


def find(rows, variant, k):
    (row,) = [r for r in rows if r["variant"] == variant and r["k"] == k]
    return row


def test_every_case_finishes_with_the_indices_of_every_robot_and_their_mean(swept):
    rows, _ = swept
    assert sorted(r["id"] for r in rows) == [0, 1, 2, 3]
    expected = runner.index_columns([(2.0, 4.0)], robots=N)
    assert len(expected) == (N + 1) * len(runner.ROBOT_SIGNALS)
    for r in rows:
        assert r["status"] == "ok" and r["stable"], r
        assert sorted(c for c in r if "@" in c) == sorted(expected)
        assert all(math.isfinite(r[c]) and r[c] >= 0 for c in expected), r


def test_the_rows_hold_exactly_the_numbers_of_the_masters_own_indices_md(swept):
    rows, kept = swept
    headings = {"e_ii (q1)": "e_ii", "e_sync,i (q1)": "e_sync", "s_i (q1)": "s_i", "q_i − q̄ (q1)": "d_i"}
    for r in rows:
        name = f"case{r['id']}"
        lines = (kept / name / name / "indices.md").read_text().splitlines()
        head = [c.strip() for c in lines[0].strip("|").split("|")]
        body = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:] if line]
        assert [b[2] for b in body] == ["1", "2", "3", "4", "mean"]
        compared = 0
        for cells in body:
            assert cells[0] == name and cells[1] == "2–4"
            who = "mean" if cells[2] == "mean" else f"robot{cells[2]}"
            for h, v in zip(head[3:], cells[3:], strict=True):
                assert r[f"{who}.{headings[h]}@{WINDOW}"] == float(v), (name, who, h)
                compared += 1
        assert compared == (N + 1) * 4


def test_the_signal_checks_and_the_k_override_cover_all_four_controllers(swept):
    rows, kept = swept
    for r in rows:
        name = f"case{r['id']}"
        with open(kept / name / name / name / "signals.csv", newline="") as f:
            data = list(csv.DictReader(f))
        for i in range(1, N + 1):
            assert {float(d[f"controller{i}.k_now"]) for d in data} == {r["k"]}, (name, i)
        tail = [d for d in data if float(d["time"]) >= 3.0]
        s_max = max(abs(float(d[f"controller{i}.s[{j}]"])) for d in tail
                    for i in range(1, N + 1) for j in range(1, 5))
        e_max = max(abs(float(d[f"controller{i}.e[{j}]"])) for d in data
                    for i in range(1, N + 1) for j in range(1, 5))
        assert r["s_max"] == s_max and r["e_max"] == e_max, name


def test_without_coupling_the_topology_changes_only_e_sync(swept):
    rows, _ = swept
    ring, all_to_all = find(rows, "ring", 0.0), find(rows, "all-to-all", 0.0)
    for i in [*range(1, N + 1), "mean"]:
        who = "mean" if i == "mean" else f"robot{i}"
        for s in ("e_ii", "s_i", "d_i"):
            assert ring[f"{who}.{s}@{WINDOW}"] == all_to_all[f"{who}.{s}@{WINDOW}"], (who, s)
    # all-to-all sums the differences to three neighbours, the ring to two
    assert all_to_all[f"mean.e_sync@{WINDOW}"] > ring[f"mean.e_sync@{WINDOW}"]


def test_coupling_pulls_the_robots_towards_their_mean_in_both_topologies(swept):
    rows, _ = swept
    for variant in ("ring", "all-to-all"):
        free, coupled = find(rows, variant, 0.0), find(rows, variant, 0.3)
        assert coupled[f"mean.d_i@{WINDOW}"] < 0.8 * free[f"mean.d_i@{WINDOW}"], variant


def test_the_stability_map_of_an_n_robot_sweep_is_a_png(swept, tmp_path):
    rows, _ = swept
    plots.stability_map(rows, tmp_path / "map.png")
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_tuner_minimises_an_n_robot_objective(tmp_path, cosim, fmu_dir):
    (tmp_path / "ring-4.toml").write_text(SCENARIO)
    spec = {"scenario": str(tmp_path / "ring-4.toml"), "variant": "ring", "duration": 2.0,
            "windows": [[1.0, 2.0]], "record_every": 200, "objective": ["mean.d_i"],
            "batch": 2, "generations": 2, "seed": 2, "params": {"k": {"low": 0.01, "high": 0.4}}}
    with sweep.dask_client(workers=2, threads=1) as client:
        rows = tune.search(client, spec, cosim, str(fmu_dir))
    assert len(rows) == 4 and rows[0]["role"] == "baseline"
    for r in rows:
        assert r["stable"] and r["objective"] == r["mean.d_i@1-2"], r
    best = tune.best_row(rows)
    # the baseline is uncoupled (k = 0): any k of the search pulls the robots together (k up
    # to 0.4: the chapter-3 law's bound ≈ 2/λ_max = 0.5 of the ring's Laplacian is above it)
    assert best["objective"] < rows[0]["objective"], best
    with pytest.raises(ValueError, match="objective"):
        tune.search(None, {**spec, "objective": ["mean.e21"]})
