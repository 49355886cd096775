"""Sweeps: configuration errors, planning, the SQLite store, kill -9 resume, Dask, export, stability maps."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acvf_design.commands.cli import main
from acvf_design.errors import ConfigError
from acvf_design.sweep import (
    COMPUTES,
    EXAMPLE_CONFIG,
    SweepStore,
    case_key,
    export_sweep,
    parse_config,
    plan,
    run_sweep,
    stability_maps,
)

REPO = Path(__file__).resolve().parents[1]

SMALL = """\
[sweep]
compute = ["metrics"]

[parameters]
k = [0.12, 0.24]
wind_speed = [0.0, 5.0]

[simulation]
duration = 6.0
dt = 0.002
"""


def small_config(extra: str = "") -> str:
    return SMALL + extra


# ------------------------------------------------------------------------------------------
# configuration and plan
# ------------------------------------------------------------------------------------------


def test_example_config_is_valid_and_has_at_least_200_distinct_cases(capsys):
    assert main(["sweep", "--example"]) == 0
    printed = capsys.readouterr().out
    assert printed == EXAMPLE_CONFIG
    cfg = parse_config(printed, "example.toml")
    cases = plan(cfg)
    assert len(cases) == 216 and len({c.key for c in cases}) == 216
    assert [c.key for c in plan(parse_config(printed))] == [c.key for c in cases]  # keys are deterministic
    assert {c.spec["wind_direction_deg"] for c in cases} == {0.0, 90.0, 180.0, 270.0}
    assert all(c.key == case_key(c.spec) for c in cases)


def test_case_keys_follow_the_parameters_not_the_labels():
    a = plan(parse_config(small_config("[initial_conditions.table1]\nstarts = [[-100.0, -20.0, 90.0]]\n")))
    renamed = small_config("[initial_conditions.mine]\nstarts = [[-100.0, -20.0, 90.0]]\n").replace(
        "[parameters]\n", '[parameters]\ninitial_conditions = "mine"\n'
    )
    b = plan(parse_config(renamed))
    assert sorted(c.key for c in a) == sorted(c.key for c in b)
    moved = plan(parse_config(small_config("[initial_conditions.table1]\nstarts = [[-100.0, -21.0, 90.0]]\n")))
    assert not {c.key for c in moved} & {c.key for c in a}
    # a gain the law does not take is merged away rather than duplicating cases
    sign = plan(parse_config(SMALL.replace("[parameters]\n", '[parameters]\nlaw = "proposed-sign"\neps = [0.5, 1.0]\n')))
    assert len(sign) == 4


def test_random_design_draws_within_ranges_reproducibly():
    text = """
[sweep]
design = "random"
cases = 12
seed = 4
[parameters]
k = {min = 0.05, max = 0.3}
wind_direction_deg = [0.0, 180.0]
"""
    cases = plan(parse_config(text))
    again = plan(parse_config(text))
    assert [c.key for c in cases] == [c.key for c in again] and len(cases) == 12
    assert all(0.05 <= c.spec["params"]["k"] <= 0.3 for c in cases)
    assert {c.spec["wind_direction_deg"] for c in cases} <= {0.0, 180.0}


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[sweep]\ndesign = 'grid'\n[parameters]\nk = [0.1,\n", "malformed TOML"),
        ("[sweep]\ncompute = ['metrics']\n\n[parameters]\nk = [0.1]\nkay = [0.2]\n", "parameters.kay (line 6): unknown parameter 'kay'"),
        ("[sweep]\ncompute = ['metrics']\nworkers = 3\n", "sweep.workers (line 3): unknown key 'workers'"),
        ("[sweeps]\ncompute = ['metrics']\n", "sweeps (line 1): unknown table"),
        ("[parameters]\nk = []\n", "parameters.k (line 2): empty design: k is an empty list"),
        ("[sweep]\ndesign = 'random'\ncases = 0\n", "sweep.cases (line 3): empty design"),
        ("[parameters]\nmu = [1.0, 0.0]\n[sweep]\ncompute = ['verify']\n", "parameters.mu (line 2): mu must be positive"),
        ("[verify]\nsamples = 100\nx = [5.0, 5.0]\n", "verify.x (line 3): [5, 5] has zero width"),
        ("[parameters]\nwind_speed = [5.0, 12.0]\n", "parameters.wind_speed (line 2): wind speed 12 m/s is at or above the airspeed"),
        ("[parameters]\npath = ['10*sin(0.05*x)', 'os.system(1)']\n", "parameters.path (line 2): path 'os.system(1)'"),
        ("[parameters]\ninitial_conditions = 'ring'\n", "no initial-condition set 'ring'"),
        ("[initial_conditions.a]\nstarts = [[1, 2]]\n[parameters]\ninitial_conditions = 'a'\n", "initial_conditions.a.starts (line 2)"),
        ("[parameters]\nk = {min = 0.1, max = 0.2}\n", "needs design = 'random'"),
        ("[sweep]\ncompute = ['fly']\n[fly]\naircraft = 'Spitfire9'\n", "fly.aircraft (line 4): unknown aircraft 'Spitfire9'"),
        ("[sweep]\ncompute = ['fly']\n[fly]\nrate = 30.0\n", "fly.rate (line 4): JSBSim rate 100 Hz must be a whole multiple"),
        ("[sweep]\ncompute = ['fly']\n[fly]\nscale = 'big'\n", "fly.scale (line 4): must be 'auto', 'none' or a positive number"),
        ("[sweep]\ncompute = ['fly']\n[fly]\nairspeed = 3.0\n", "fly.airspeed (line 4): in some cases: wind speed 5 m/s is above 1.5 x the airspeed"),
    ],
)
def test_bad_configs_name_the_key_and_line(text, needle):
    with pytest.raises(ConfigError) as info:
        parse_config(text, "bad.toml")
    message = str(info.value)
    assert needle in message and message.startswith("bad.toml") and "\n" not in message


def test_cli_bad_config_is_one_line(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[parameters]\nk = [0.1]\nkk = 2\n")
    assert main(["sweep", str(cfg), "--store", str(tmp_path / "s.db")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and "parameters.kk (line 3)" in err and "\n" not in err
    assert main(["sweep", str(cfg)]) == 2
    assert "--store" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "missing.toml"), "--store", str(tmp_path / "s.db")]) == 2
    assert "cannot read" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------
# store, resume, export
# ------------------------------------------------------------------------------------------


def test_rerun_computes_only_missing_cases_and_exports(tmp_path):
    store = tmp_path / "s.db"
    cfg = parse_config(small_config())
    first = run_sweep(cfg, store, workers=0)
    assert (first.cases_total, first.cases_done, first.cases_computed) == (4, 4, 4)
    again = run_sweep(cfg, store, workers=0)
    assert (again.cases_done, again.cases_computed) == (4, 0)
    bigger = parse_config(small_config().replace("k = [0.12, 0.24]", "k = [0.12, 0.24, 0.48]"))
    grown = run_sweep(bigger, store, workers=0)
    assert (grown.cases_total, grown.cases_done, grown.cases_computed) == (6, 6, 2)
    with SweepStore(store) as db:
        rows = db.rows(c.key for c in plan(bigger))
        assert db.integrity() == "ok"
    # stronger wind from the Table I start settles differently: results are per case, not copies
    efforts = {(r["spec"]["params"]["k"], r["spec"]["wind_speed"]): r["result"]["metrics"]["first_effort"] for r in rows}
    assert len(set(efforts.values())) == 6
    pq = pytest.importorskip("pyarrow.parquet")

    csv_path = export_sweep(bigger, store, tmp_path / "out.csv")
    pq_path = export_sweep(bigger, store, tmp_path / "out.parquet")
    table = pq.read_table(pq_path)
    assert table.num_rows == 6 and {"key", "k", "wind_speed", "metrics.settled_fraction", "metrics.first_effort"} <= set(table.column_names)
    assert sorted(table.column("metrics.first_effort").to_pylist()) == sorted(efforts.values())
    lines = csv_path.read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("key,status,error,path,law")


def test_user_errors_are_stored_and_crashes_are_retried(tmp_path, monkeypatch):
    store = tmp_path / "s.db"
    paths = '[parameters]\npath = ["10*sin(0.05*x)", "sqrt(x)"]\n'
    # metrics only: a case whose only start lies where the path is undefined has no run at all, an error of the case
    summary = run_sweep(parse_config(small_config().replace("[parameters]\n", paths)), store, workers=0)
    assert (summary.cases_total, summary.cases_errors) == (8, 4)
    with SweepStore(store) as db:
        sqrt_rows = [r for r in db.rows() if r["spec"]["path"] == "sqrt(x)"]
    assert len(sqrt_rows) == 4 and all(
        r["status"] == "error" and "no start of the case could be flown" in r["error"] and "x = -100" in r["error"] for r in sqrt_rows
    )
    # verify over x in [-150, 150]: sqrt(x) is undefined in the box, a user error of the case, stored as such
    with_verify = (
        small_config("[verify]\nsamples = 256\n")
        .replace("[parameters]\n", paths)
        .replace('compute = ["metrics"]', 'compute = ["metrics", "verify"]')
    )
    summary = run_sweep(parse_config(with_verify), tmp_path / "v.db", workers=0)
    assert (summary.cases_total, summary.cases_done, summary.cases_errors) == (8, 8, 4)
    with SweepStore(tmp_path / "v.db") as db:
        errors = [r for r in db.rows() if r["status"] == "error"]
    assert len(errors) == 4 and all("PathDomainError" in r["error"] and r["spec"]["path"] == "sqrt(x)" for r in errors)
    assert run_sweep(parse_config(with_verify), tmp_path / "v.db", workers=0).cases_computed == 0  # errors are not retried

    store2 = tmp_path / "s2.db"
    real = COMPUTES["metrics"]

    def flaky(specs, results):  # a bug in one case of the batch: the batch is rerun case by case
        if any(s["params"]["k"] == 0.24 for s in specs):
            raise RuntimeError("simulated bug")
        return real(specs, results)

    monkeypatch.setitem(COMPUTES, "metrics", flaky)
    broken = run_sweep(parse_config(small_config()), store2, workers=0)
    assert (broken.cases_computed, broken.cases_failed, broken.cases_done) == (2, 2, 2)
    assert "RuntimeError: simulated bug" in broken.failures[0]
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(small_config())
    assert main(["sweep", str(cfg_path), "--store", str(tmp_path / "s3.db"), "--json"]) == 1  # a crashed case: exit status 1
    monkeypatch.setitem(COMPUTES, "metrics", real)
    fixed = run_sweep(parse_config(small_config()), store2, workers=0)
    assert (fixed.cases_computed, fixed.cases_failed, fixed.cases_done) == (2, 0, 4)


KILL_CONFIG = """\
[sweep]
compute = ["metrics"]

[parameters]
k = [0.08, 0.1, 0.12, 0.14, 0.16, 0.18]
eta = [0.6, 0.8, 1.0, 1.2, 1.4]
initial_conditions = "spread"

[initial_conditions.spread]
random = 64

[simulation]
duration = 10.0
dt = 0.001
"""


#: The same design with far more work per case (30 cases, 1,024 starts each: ~6e8 RK4 steps), so a run interrupted
#: after a second is certainly still computing however fast the kernels are.
LONG_KILL_CONFIG = KILL_CONFIG.replace("random = 64", "random = 1024")


def _count(store: Path) -> int:
    if not store.exists():
        return 0
    try:
        db = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5)
        try:
            return int(db.execute("SELECT count(*) FROM cases").fetchone()[0])
        finally:
            db.close()
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_kill_9_mid_run_loses_only_cases_in_flight_and_resumes(tmp_path):
    cfg_path = tmp_path / "kill.toml"
    cfg_path.write_text(KILL_CONFIG)
    store = tmp_path / "kill.db"
    total = len(plan(parse_config(KILL_CONFIG)))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "acvf_design.commands.cli", "sweep", str(cfg_path), "--store", str(store), "--json"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 90
        while _count(store) < 4 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the coordinator and its worker processes, at once
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    with SweepStore(store) as db:
        assert db.integrity() == "ok"
        survived = db.rows()
    n_after_kill = len(survived)
    assert 4 <= n_after_kill < total
    assert all(r["status"] == "ok" and r["result"]["metrics"]["starts"] == 64 for r in survived)  # every stored row complete
    killed_run = {r["run_id"] for r in survived}
    assert len(killed_run) == 1

    resumed = run_sweep(parse_config(KILL_CONFIG), store, workers=0)
    assert resumed.cases_computed == total - n_after_kill
    assert resumed.cases_done == resumed.cases_total == total
    with SweepStore(store) as db:
        assert db.integrity() == "ok"
        rows = db.rows()
        runs = db.db.execute("SELECT run_id, finished_at, cases_computed FROM runs ORDER BY started_at").fetchall()
    assert len(rows) == total and len({r["key"] for r in rows}) == total
    per_run = {run_id: sum(1 for r in rows if r["run_id"] == run_id) for run_id, _, _ in runs}
    (first_id, first_finished, _), (second_id, second_finished, second_computed) = runs
    assert first_finished is None and second_finished is not None  # the killed run never finished
    assert per_run[first_id] == n_after_kill and per_run[second_id] == second_computed == total - n_after_kill  # none computed twice


def test_dask_local_cluster_gives_the_same_results_as_local(tmp_path):
    LocalCluster = pytest.importorskip("distributed").LocalCluster

    cfg = parse_config(small_config())
    local = run_sweep(cfg, tmp_path / "local.db", workers=0)
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, host="127.0.0.1", protocol="tcp://", dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        remote = run_sweep(cfg, tmp_path / "dask.db", scheduler=address)
    assert (remote.cases_total, remote.cases_computed, remote.cases_done) == (4, 4, 4) and remote.scheduler == address
    with SweepStore(tmp_path / "local.db") as a, SweepStore(tmp_path / "dask.db") as b:
        ra = {r["key"]: r["result"] for r in a.rows()}
        rb = {r["key"]: r["result"] for r in b.rows()}
    assert ra == rb and local.cases_computed == 4


def test_unreachable_scheduler_is_a_one_line_error(tmp_path, capsys):
    pytest.importorskip("distributed")
    cfg = tmp_path / "c.toml"
    cfg.write_text(small_config())
    code = main(
        ["sweep", str(cfg), "--store", str(tmp_path / "s.db"), "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "2", "--json"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("acvf: error: cannot reach the Dask scheduler") and "\n" not in err


def test_cli_sweep_json_contract_and_dry_run(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(small_config())
    store = tmp_path / "s.db"
    assert main(["sweep", str(cfg), "--store", str(store), "--dry-run", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cases_done"] == 0
    assert main(["sweep", str(cfg), "--store", str(store), "--workers", "0", "--export", str(tmp_path / "o.csv"), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert (payload["cases_total"], payload["cases_done"], payload["cases_computed"]) == (4, 4, 4)
    assert payload["export"].endswith("o.csv") and (tmp_path / "o.csv").exists()
    assert main(["sweep", str(cfg), "--store", str(store), "--export", str(tmp_path / "o.xlsx")]) == 2


# ------------------------------------------------------------------------------------------
# stability maps
# ------------------------------------------------------------------------------------------


def test_stability_maps_pivot_the_grids(tmp_path):
    maps = stability_maps(
        tmp_path / "maps.db",
        k_values=(0.06, 0.24),
        eta_values=(0.5, 2.0),
        wind_speeds=(0.0, 5.0),
        wind_directions_deg=(0.0, 180.0),
        starts=2,
        duration=12.0,
        dt=0.002,
        verify_samples=512,
        workers=0,
    )
    d = maps.to_dict()
    for grid in (d["gains"], d["winds"]):
        for key in ("settled_fraction", "worst_settling_time_s", "max_vdot"):
            assert len(grid[key]) == 2 and all(len(line) == 2 for line in grid[key])
        assert all(0.0 <= v <= 1.0 for line in grid["settled_fraction"] for v in line)
        assert all(v > 0 for line in grid["max_vdot"] for v in line)  # Theorem 1's V is violated in every cell
    # the wind map's calm row does not depend on direction; the windy row does
    calm, windy = d["winds"]["max_vdot"]
    assert calm[0] == pytest.approx(calm[1]) and windy[0] != pytest.approx(windy[1])
    again = stability_maps(
        tmp_path / "maps.db",
        k_values=(0.06, 0.24),
        eta_values=(0.5, 2.0),
        wind_speeds=(0.0, 5.0),
        wind_directions_deg=(0.0, 180.0),
        starts=2,
        duration=12.0,
        dt=0.002,
        verify_samples=512,
        workers=0,
    )
    assert again.to_dict()["gains"] == d["gains"]
    assert all(run["cases_computed"] == 0 for run in again.settings["runs"])


def test_ocp_bound_per_case_is_below_the_laws_effort(tmp_path):
    text = """
[sweep]
compute = ["ocp"]
[parameters]
k = 0.12
[ocp]
intervals = 150
"""
    cfg = parse_config(text)
    assert cfg.compute == ("metrics", "ocp")  # the bound needs the law's run (its settling time and effort)
    summary = run_sweep(cfg, tmp_path / "ocp.db", workers=0)
    assert summary.cases_computed == 1
    with SweepStore(tmp_path / "ocp.db") as db:
        (row,) = db.rows()
    metrics, ocp = row["result"]["metrics"], row["result"]["ocp"]
    assert ocp["settle_by_s"] == pytest.approx(metrics["first_settling_time_s"])
    assert 0 < ocp["effort_best_found"] <= metrics["first_effort"] * 1.01 and ocp["gap"] >= 0.99


# ------------------------------------------------------------------------------------------
# fly: each case on a JSBSim 6-DoF airframe
# ------------------------------------------------------------------------------------------

FLY = """\
[sweep]
compute = ["fly"]

[parameters]
k = [0.12, 0.24]

[fly]
duration = 5.0
turbulence = "none"
"""


def test_fly_stores_sixdof_metrics_of_the_flight_and_resumes(tmp_path):
    import math

    from acvf_design.sixdof.guided_flight import FlightSetup, fly
    from acvf_design.sweep.compute import kernel_only
    from acvf_design.sweep.run import make_batches

    cfg = parse_config(FLY)
    cases = plan(cfg)
    assert len(cases) == 2 and not any(kernel_only(c.spec) for c in cases)  # so --workers defaults to processes
    assert all(c.spec["fly"]["scale"] == pytest.approx((25.0 / 10.0) ** 2) for c in cases)  # J3Cub's 25 m/s from the case's 10
    long = plan(parse_config(FLY.replace("duration = 5.0", "duration = 60.0")))
    assert len(make_batches(cases, workers=1)) == 1 and len(make_batches(long, workers=1)) == 2  # a minute's flight is a batch of its own
    store = tmp_path / "fly.db"
    first = run_sweep(cfg, store, workers=0)
    assert (first.cases_total, first.cases_computed, first.cases_errors) == (2, 2, 0)
    with SweepStore(store) as db:
        rows = {r["spec"]["params"]["k"]: r for r in db.rows()}
    for row in rows.values():
        got = row["result"]["fly"]
        assert set(row["result"]) == {"fly"} and got["status"] == "flown" and got["aircraft"] == "J3Cub"
        assert got["sixdof_peak_bank_deg"] > 0 and got["sixdof_altitude_excursion_m"] is not None
        assert got["kinematic_peak_bank_deg"] <= 30.0 + 1e-6  # the kinematic run is bank-limited
    assert rows[0.12]["result"]["fly"]["sixdof_final_error_m"] != rows[0.24]["result"]["fly"]["sixdof_final_error_m"]
    # the stored flight is the one `fly` gives for the case: its wind, start, gains and scale
    setup = FlightSetup(duration=5.0, wind_speed=5.0, wind_direction=math.radians(30.0))
    direct = fly("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.radians(90.0)), setup, rows[0.24]["spec"]["params"], scale=6.25)
    for name, value in direct.sixdof.to_dict().items():
        stored = rows[0.24]["result"]["fly"][f"sixdof_{name}"]
        assert stored == value if value is None else stored == pytest.approx(value, rel=1e-9, abs=1e-12), name
    again = run_sweep(cfg, store, workers=0)
    assert (again.cases_done, again.cases_computed) == (2, 0)


def test_fly_runs_on_a_dask_cluster_as_locally(tmp_path):
    LocalCluster = pytest.importorskip("distributed").LocalCluster

    cfg = parse_config(FLY.replace("k = [0.12, 0.24]", "k = 0.12"))
    run_sweep(cfg, tmp_path / "local.db", workers=0)
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, host="127.0.0.1", protocol="tcp://", dashboard_address=None
    ) as cluster:
        remote = run_sweep(cfg, tmp_path / "dask.db", scheduler=cluster.scheduler_address)
    assert (remote.cases_computed, remote.cases_errors) == (1, 0)
    with SweepStore(tmp_path / "local.db") as a, SweepStore(tmp_path / "dask.db") as b:
        (ra,), (rb,) = [r["result"] for r in a.rows()], [r["result"] for r in b.rows()]
    assert ra == rb and ra["fly"]["status"] == "flown"


# ------------------------------------------------------------------------------------------
# batches on the kernel, limits, processes
# ------------------------------------------------------------------------------------------


def test_a_batch_gives_each_case_what_it_gives_alone():
    from acvf_design.sweep import compute_batch, compute_case
    from acvf_design.sweep.run import group_key, make_batches

    text = small_config("[initial_conditions.two]\nstarts = [[-100.0, -20.0, 90.0], [-80.0, 15.0, -45.0]]\n").replace(
        "wind_speed = [0.0, 5.0]", 'wind_speed = [0.0, 5.0]\nairspeed = [10.0, 12.0]\ninitial_conditions = ["table1", "two"]'
    )
    text = text.replace('compute = ["metrics"]', 'compute = ["metrics", "verify"]') + "[verify]\nsamples = 512\n"
    cases = plan(parse_config(text))
    assert len(cases) == 16 and len({group_key(c.spec) for c in cases}) == 1
    batched = compute_batch([c.spec for c in cases])
    for case, outcome in zip(cases, batched, strict=True):
        alone = compute_case(case.spec)
        assert outcome["status"] == alone["status"] == "ok"
        got, want = outcome["result"], alone["result"]
        assert got["verify"] == want["verify"]
        for key, value in want["metrics"].items():
            if isinstance(value, int | float):
                assert got["metrics"][key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
            else:  # the stop reason: None or the same text
                assert got["metrics"][key] == value, key
    efforts = [o["result"]["metrics"]["mean_effort"] for o in batched]
    assert len(set(efforts)) == 16  # every case its own gains, wind, airspeed and starts
    # two paths are two groups; a split keeps the plan's cases, each once
    two = plan(parse_config(text.replace("[parameters]\n", '[parameters]\npath = ["10*sin(0.05*x)", "0.008*x**2"]\n')))
    batches = make_batches(two, workers=2)
    assert sorted(c.key for b in batches for c in b) == sorted(c.key for c in two)
    assert all(len({group_key(c.spec) for c in b}) == 1 for b in batches) and len(batches) >= 2


def test_model_options_reach_the_case_and_split_the_groups():
    from acvf_design.sweep.compute import model_of
    from acvf_design.sweep.run import group_key

    cases = plan(parse_config(small_config().replace("[parameters]\n", "[parameters]\na_max = [2.0, 50.0]\n")))
    assert {c.spec["model"]["a_max"] for c in cases} == {2.0, 50.0} and len({group_key(c.spec) for c in cases}) == 2
    assert {model_of(c.spec).a_max for c in cases} == {2.0, 50.0}
    outcome = run_sweep(parse_config(small_config().replace("[parameters]\n", "[parameters]\na_max = 0.5\n")), ":memory:", workers=0)
    assert outcome.cases_computed == 4
    for bad, needle in (("bank_limit_deg = 95.0", "between 0 and 90"), ("roll_tau_s = -1.0", "non-negative")):
        with pytest.raises(ConfigError, match=needle):
            parse_config(small_config().replace("[parameters]\n", f"[parameters]\n{bad}\n"))


@pytest.mark.parametrize(
    "axes, needle",
    [
        ("k = {start = 0.1, stop = 1.0, num = 100000}\neta = {start = 0.1, stop = 1.0, num = 100000}", "10,000,000,000 cases"),
        ("k = {start = 0.1, stop = 1.0, num = 1000000000}", "num = 1,000,000,000"),
    ],
)
def test_huge_designs_are_refused_before_planning(axes, needle):
    text = f'[sweep]\ncompute = ["metrics"]\n[parameters]\n{axes}\n'
    started = time.perf_counter()
    with pytest.raises(ConfigError, match=needle) as info:
        parse_config(text)
    assert time.perf_counter() - started < 5 and "max_cases" in str(info.value)
    random = '[sweep]\ndesign = "random"\ncases = 1000000000\n[parameters]\nk = {min = 0.1, max = 1.0}\n'
    with pytest.raises(ConfigError, match="1,000,000,000 cases"):
        parse_config(random)
    small = "[parameters]\nk = {start = 0.1, stop = 1.0, num = 30}\n"
    assert len(plan(parse_config(small))) == 30
    with pytest.raises(ConfigError, match="above the limit of 20 cases"):
        parse_config(small, max_cases=20)
    with pytest.raises(ConfigError, match="starts per case"):
        parse_config("[parameters]\ninitial_conditions = 'r'\n[initial_conditions.r]\nrandom = 100000000\n")


def test_verify_options_of_the_full_method_are_refused_with_the_sampled_one():
    with pytest.raises(ConfigError, match="method = 'full'"):
        parse_config(small_config("[verify]\nrefine = true\n").replace('compute = ["metrics"]', 'compute = ["verify"]'))


def test_the_numpy_sampler_draws_the_compiled_samplers_states():
    import math

    from acvf_design.analysis.sampling import sample_vdot, sample_vdot_numpy
    from acvf_design.codegen.compiler import compiler_available
    from acvf_design.laws.derive import derive
    from acvf_design.sim.model import Model

    if not compiler_available():
        pytest.skip("the reference is the compiled sampler: no C compiler here")
    d = derive("10*sin(0.05*x)", "proposed")
    box = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi))
    for seed, n, wind in ((0, 3001, (0.0, 0.0)), (7, 1000, (5.0, 0.5))):  # not whole tiles of 256; chunks of 512 below
        args = (d, n, box, Model(10.0, *wind), {"k": 0.12, "mu": 1.0}, "vdot", seed)
        want, got = sample_vdot(*args, threads=1), sample_vdot_numpy(*args, chunk=512)
        assert (got.samples, got.nonfinite) == (want.samples, want.nonfinite) and abs(got.positive - want.positive) <= 1
        assert got.max == pytest.approx(want.max, rel=1e-12) and got.state == want.state  # the same sample, bit for bit


def test_without_a_c_compiler_sampled_verify_cases_fall_back_to_numpy(tmp_path):
    """``ACVF_CC=`` (no compiler): the sweep warns once, computes every case on NumPy and stores what the compiled run stores."""
    text = small_config("[verify]\nsamples = 1024\n").replace('compute = ["metrics"]', 'compute = ["metrics", "verify"]')
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text)
    run_sweep(parse_config(text), tmp_path / "cc.db", workers=0)
    env = {**os.environ, "ACVF_CC": ""}
    command = [sys.executable, "-m", "acvf_design.commands.cli", "sweep", str(cfg_path), "--store", str(tmp_path / "nocc.db"), "--json"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=env, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("compiled kernels unavailable") == 1
    with SweepStore(tmp_path / "cc.db") as a, SweepStore(tmp_path / "nocc.db") as b:
        compiled = {r["key"]: r for r in a.rows()}
        fallback = {r["key"]: r for r in b.rows()}
    assert compiled.keys() == fallback.keys() and len(fallback) == 4
    for key, row in fallback.items():
        assert row["status"] == "ok" and "NumPy" in row["result"]["verify"]["method"]
        got, want = row["result"], compiled[key]["result"]
        for name in ("metrics", "verify"):
            for field, value in want[name].items():
                if isinstance(value, float):  # NumPy against the kernels: 1e-9 relative (the V-dot maximum is the same sample)
                    assert got[name][field] == pytest.approx(value, rel=1e-9, abs=1e-12), (name, field)
                elif field != "method":
                    assert got[name][field] == value, (name, field)


def test_a_missing_compiler_is_a_crash_retried_not_a_stored_error(tmp_path, monkeypatch):
    from acvf_design.codegen.compiler import CompilerUnavailable

    def no_compiler(specs, results):
        raise CompilerUnavailable("no C compiler found")

    monkeypatch.setitem(COMPUTES, "metrics", no_compiler)
    summary = run_sweep(parse_config(small_config()), tmp_path / "s.db", workers=0)
    assert (summary.cases_failed, summary.cases_errors, summary.cases_done) == (4, 0, 0)


@pytest.mark.slow
def test_the_full_verify_method_runs_the_complete_verification():
    text = small_config('[verify]\nmethod = "full"\nsamples = 256\n').replace('compute = ["metrics"]', 'compute = ["verify"]')
    cfg = parse_config(text.replace("k = [0.12, 0.24]", "k = 0.12").replace("wind_speed = [0.0, 5.0]", "wind_speed = 5.0"))
    assert [c.spec["verify"]["method"] for c in plan(cfg)] == ["full"]
    summary = run_sweep(cfg, ":memory:", workers=0)
    assert summary.cases_computed == 1


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_with_a_killed_coordinator_and_ctrl_c_says_what_is_stored(tmp_path):
    cfg_path = tmp_path / "kill.toml"
    cfg_path.write_text(LONG_KILL_CONFIG)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    command = [sys.executable, "-m", "acvf_design.commands.cli", "sweep", str(cfg_path), "--workers", "1"]
    proc = subprocess.Popen([*command, "--store", str(tmp_path / "a.db")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while time.monotonic() < deadline and proc.poll() is None:
            workers = [p for p in _children(proc.pid) if "spawn" in Path(f"/proc/{p}/cmdline").read_text(errors="replace")]
            if workers:
                break
            time.sleep(0.05)
        assert workers and proc.poll() is None
        time.sleep(1.0)  # the worker is computing (or still importing)
        proc.kill()  # the coordinator alone
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(p) for p in workers), "a worker outlived its coordinator"
    finally:
        if proc.poll() is None:
            proc.kill()
    # a test run started in the background inherits SIGINT ignored (non-interactive shells do that to '&' jobs), and Python
    # then installs no KeyboardInterrupt: give the sweep the default disposition, as in a terminal
    proc = subprocess.Popen(
        [*command, "--store", str(tmp_path / "b.db")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    while not _children(proc.pid) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    stored = _count(tmp_path / "b.db")
    assert proc.returncode == 130, err
    assert "Exception ignored" not in err and "Traceback" not in err, err
    assert f"interrupted: {stored} of 30 cases stored" in err and "rerun to resume" in err


def test_roll_dynamics_and_the_band_reach_every_case(tmp_path):
    import numpy as np

    from acvf_design.sim.simulate import simulate_batch
    from acvf_design.sweep.compute import case_starts, model_of

    text = small_config().replace("[parameters]\n", "[parameters]\nroll_tau_s = 0.5\nroll_rate_limit_deg_s = 60.0\nroll_delay_s = 0.1\n")
    text = text.replace("dt = 0.002\n", "dt = 0.002\nband = 1.0\n")
    cfg = parse_config(text)
    cases = plan(cfg)
    assert all(c.spec["simulation"]["band"] == 1.0 for c in cases)
    assert {c.key for c in cases}.isdisjoint(c.key for c in plan(parse_config(small_config())))
    store = tmp_path / "lagged.db"
    assert run_sweep(cfg, store, workers=0).cases_computed == 4
    with SweepStore(store) as db:
        rows = db.rows(c.key for c in cases)
    for row in rows:
        spec = row["spec"]
        model = model_of(spec)
        assert model.roll_tau == 0.5 and model.roll_delay == 0.1
        alone = simulate_batch(spec["path"], spec["law"], case_starts(spec), model, spec["params"], duration=6.0, dt=0.002, band=1.0)
        assert row["result"]["metrics"]["mean_effort"] == pytest.approx(np.mean([m.control_effort for m in alone.metrics]), rel=1e-12)
