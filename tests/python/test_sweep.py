"""The sweep and tuning tool (tools/tuning) end to end: a grid file through the
command line on a Dask LocalCluster (2 workers, 1 thread each), one Rust-master run per task,
into a results table whose stability flag separates known-stable from known-unstable
set-ups; and the tuner's bookkeeping on a tiny search.

Known set-ups (6 s runs of scenario (b) with q1 adaptive, docs/tuning.md):
* constant k = 0, report's gains: stable with either law;
* law 1 (chapter 3, q''_r from backward differences) with k = 1.5: the plant discards a
  step within 0.1 s (law 1 is unstable from k ~ 0.99, docs/tuning/k_boundary.csv);
* law 4 (q''_d, eqs. 5.10/5.11) with k = 1.5: stable;
* Gamma[1] = 1e-8 (adaptation 10^4 times faster than eq. 4.5): the run finishes but the
  B_v1 estimate changes sign — the drift section 4.1 calls a failure — so it is flagged.
"""

from __future__ import annotations

import csv
import math
import pathlib
import subprocess
import sys
import tomllib

import pytest

from tools.cftsync import scenario
from tools.cftsync.paths import REPO
from tools.tuning import runner, sweep, tune


GRID = """
scenario = "scenarios/b-adaptation.toml"
variant = "adaptive"
duration = 6.0
windows = [[3.0, 6.0]]
record_every = 100

[grid]
law = [1, 4]
k = [0.0, 1.5]
"Gamma[1]" = [0.0, 1e-8]   # 0: the robot's eq. 4.5 value
"""


@pytest.fixture(scope="module")
def table(tmp_path_factory, cosim, fmu_dir) -> tuple[list[dict], pathlib.Path]:
    tmp = tmp_path_factory.mktemp("sweep")
    (tmp / "grid.toml").write_text(GRID)
    out, png = tmp / "results.csv", tmp / "map.png"
    subprocess.run([sys.executable, "-m", "tools.tuning", "sweep", "--grid", str(tmp / "grid.toml"),
                    "--out", str(out), "--stability-map", str(png), "--workers", "2", "--threads", "1",
                    "--cosim", cosim, "--fmus", str(fmu_dir)], cwd=REPO, check=True)
    return sweep.read_csv(out), png


def find(rows, law, k, gamma):
    (row,) = [r for r in rows if r["law"] == law and r["k"] == k and r["Gamma[1]"] == gamma]
    return row


def test_sweep_table_has_one_row_per_case_with_indices_and_verdict(table):
    rows, _ = table
    assert len(rows) == 8
    assert sorted(r["id"] for r in rows) == list(range(8))
    with_window = [f"{s}@3-6" for s in runner.INDEX_SIGNALS]
    for col in ["law", "k", "Gamma[1]", "status", "fail_time", "stable", *with_window, *runner.LIMITS]:
        assert col in rows[0], col
    for r in rows:
        if r["status"] == "ok":
            assert all(math.isfinite(r[c]) and r[c] >= 0 for c in with_window), r
        else:
            assert all(math.isnan(r[c]) for c in with_window), r
            assert 0 < r["fail_time"] < 6.0, r


def test_stability_flag_is_true_for_the_reports_set_up(table):
    rows, _ = table
    for law in (1, 4):
        r = find(rows, law, 0.0, 0.0)
        assert r["status"] == "ok" and r["stable"], r
    assert find(rows, 4, 1.5, 0.0)["stable"]


def test_law_1_with_k_1_5_is_flagged_unstable_because_the_plant_discards(table):
    rows, _ = table
    for gamma in (0.0, 1e-8):
        r = find(rows, 1, 1.5, gamma)
        assert r["status"] == "discard" and not r["stable"], r
        assert "Discard" in r["message"]


def test_a_finished_run_with_drifting_estimates_is_flagged_unstable(table):
    rows, _ = table
    r = find(rows, 1, 0.0, 1e-8)
    assert r["status"] == "ok", r
    assert r["theta_ratio"] > runner.LIMITS["theta_ratio"], r
    assert not r["stable"]


def test_stability_map_is_a_png(table):
    _, png = table
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_overrides_write_a_scenario_the_toml_reader_gives_back():
    base = scenario.load(REPO / "scenarios" / "b-adaptation.toml")
    values = base.variant("non-adaptive")
    scenario.apply_overrides(values, {"k": [[0.0, 0.0], [5.0, 0.3]], "Kp[1]": 1500.0,
                                      "plant2.noise_std[1]": 1e-4, "controller.law": 4})
    text = scenario.to_toml("t", "d", 10.0, 5e-4, 7, 1, [(1.0, 2.0)], values)
    doc = tomllib.loads(text)
    for c in ("controller1", "controller2"):
        assert doc[c]["k_schedule_n"] == 2
        assert (doc[c]["k_schedule_t[2]"], doc[c]["k_schedule_k[2]"]) == (5.0, 0.3)
        assert doc[c]["Kp[1]"] == 1500.0 and doc[c]["law"] == 4
        assert doc[c]["joint_mode[1]"] == 2  # the variant's override survives
    assert doc["plant2"]["noise_std[1]"] == 1e-4 and "noise_std[1]" not in doc["plant1"]
    assert doc["window"] == [{"from": 1.0, "to": 2.0}] and doc["record_every"] == 7
    constant = base.variant("adaptive")
    scenario.apply_overrides(constant, {"k": 0.4})
    assert constant["controller1"]["k_schedule_n"] == 0 and constant["controller1"]["k"] == 0.4
    assert not any(key.startswith("k_schedule_t") for key in constant["controller1"])


def test_a_grid_expands_to_its_cartesian_product_with_fixed_values():
    cases = sweep.expand_grid({"scenario": "s.toml", "duration": 5.0, "fixed": {"Kd[1]": 50.0},
                               "grid": {"law": [1, 4], "variant": ["a", "b"], "k": [0.1, 0.2, 0.3]}})
    assert len(cases) == 12
    assert {(c["variant"], c["params"]["law"], c["params"]["k"]) for c in cases} == {
        (v, law, k) for v in "ab" for law in (1, 4) for k in (0.1, 0.2, 0.3)}
    assert all(c["params"]["Kd[1]"] == 50.0 and c["duration"] == 5.0 for c in cases)


TUNE = """
scenario = "scenarios/b-adaptation.toml"
variant = "adaptive"
duration = 3.0
windows = [[2.0, 3.0]]
record_every = 200
objective = ["e11", "e22"]
batch = 3
generations = 2
seed = 3
[params."Kp[1]"]
low = 500.0
high = 4000.0
[params."Gamma[1]"]
low = 1e-5
high = 1e-3
[verify]
duration = 4.0
windows = [[3.0, 4.0]]
"""


def test_tuner_evaluates_baseline_and_proposals_and_verifies_the_best(tmp_path, cosim, fmu_dir):
    spec = tomllib.loads(TUNE)
    with sweep.dask_client(workers=2, threads=1) as client:
        rows = tune.search(client, spec, cosim, str(fmu_dir))
        best = tune.best_row(rows)
        checked, ratios = tune.verify(client, spec, best, cosim, str(fmu_dir))
    assert len(rows) == 6
    assert [r["role"] for r in rows].count("baseline") == 1
    assert [r["generation"] for r in rows] == [0, 0, 0, 1, 1, 1]
    for r in rows:
        expected = r["e11@2-3"] + r["e22@2-3"] if r["stable"] else math.inf
        assert r["objective"] == expected
        if r["role"] != "baseline":
            assert 500.0 <= r["Kp[1]"] <= 4000.0 and 1e-5 <= r["Gamma[1]"] <= 1e-3
    assert best["objective"] == min(r["objective"] for r in rows if r["role"] != "baseline")
    assert checked[1]["Kp[1]"] == best["Kp[1]"] and "Kp[1]" not in checked[0]
    for col, ratio in ratios.items():
        assert ratio == pytest.approx(checked[0][col] / checked[1][col])
    text = tune.summary(spec, rows, checked, ratios)
    assert "| e11@3-4 |" in text
    sweep.write_csv(rows, tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == 6
