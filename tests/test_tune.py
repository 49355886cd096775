"""``acvf tune``: the gain space, the penalised cost, reproducibility, and the tuned gains re-flown by ``acvf simulate``."""

import json
import math
import time

import numpy as np
import pytest

from acvf_design.analysis.tune import TuneProblem, evaluate, gain_space, scenario_set, tune
from acvf_design.analysis.tune.objective import PENALTY
from acvf_design.commands.cli import main
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model

PATH = "10*sin(0.05*x)"
START = (-100.0, -20.0, math.pi / 2)
WIND = (5.0, math.radians(30.0))


def test_the_gain_space_is_searched_in_log10_within_the_bounds():
    space = gain_space("proposed")
    assert space.names == ("k", "eta", "eps")
    z = space.vector(space.default_gains())
    assert np.allclose(np.power(10.0, z), [0.12, 1.0, 1.0])
    gains = space.gains(np.array(space.log_bounds).T[1])
    assert gains["k"] == pytest.approx(space.upper[0])
    # a law with no table entry is tuned over its positive gains around the defaults, never alpha
    other = gain_space("lqr")
    assert "alpha" not in other.names and other.names
    # L1's capture angle and NPFG's wind estimate are not gains
    assert gain_space("l1").names == ("period", "damping")
    assert gain_space("npfg").names == ("period", "damping")


@pytest.mark.parametrize(
    "kwargs",
    [{"bounds": {"nope": (1.0, 2.0)}}, {"bounds": {"k": (2.0, 1.0)}}, {"bounds": {"alpha": (0.5, 2.0)}}, {"only": ["w_x"]}],
)
def test_bad_gain_spaces_are_one_line_errors(kwargs):
    with pytest.raises(ParameterError):
        gain_space("proposed", **kwargs)


def test_a_feasible_candidate_always_costs_less_than_an_infeasible_one():
    d = derive(PATH, "proposed")
    cases = scenario_set([START], [WIND])
    problem = TuneProblem(d, cases, Model(10.0, *WIND), settle_by=6.0, bank_limit=None, duration=8.0, dt=5e-3)
    # the paper's gains settle in ~4.2 s; a tiny eta turns far too slowly to settle by 6 s
    out = evaluate(problem, {"k": np.array([0.12, 0.12]), "eta": np.array([1.0, 0.05]), "eps": np.array([1.0, 1.0])})
    assert out.feasible[0, 0] and not out.feasible[1, 0]
    assert out.cost[0] == pytest.approx(out.effort[0, 0])
    assert out.cost[1] > PENALTY > out.cost[0]
    # a settle-by the paper's gains miss: settling late costs less than not settling, and later costs more
    tight = TuneProblem(d, cases, Model(10.0, *WIND), settle_by=3.0, bank_limit=None, duration=8.0, dt=5e-3)
    late = evaluate(tight, {"k": np.array([0.12, 0.12]), "eta": np.array([1.0, 0.05]), "eps": np.array([1.0, 1.0])})
    assert not late.feasible.any() and late.settled[0, 0] and not late.settled[1, 0]
    assert PENALTY < late.cost[0] < late.cost[1]
    assert late.cost[0] == pytest.approx(PENALTY * (1 + (late.settling_time[0, 0] - 3.0) / 3.0))


def test_bad_problems_are_one_line_errors():
    d = derive(PATH, "proposed")
    cases = scenario_set([START], [WIND])
    with pytest.raises(ParameterError):
        TuneProblem(d, cases, Model(10.0, *WIND), settle_by=20.0, bank_limit=None, duration=15.0, dt=5e-3)
    with pytest.raises(ParameterError):
        TuneProblem(d, cases, Model(10.0, *WIND), settle_by=6.0, bank_limit=None, duration=15.0, dt=5e-3, robust="best")
    with pytest.raises(ParameterError):
        TuneProblem(d, scenario_set([START], [(12.0, 0.0)]), Model(10.0, *WIND), settle_by=6.0, bank_limit=None, duration=15.0, dt=5e-3)
    assert main(["tune", "--wind", "10,0", "--maxiter", "1", "--json"]) == 2
    assert main(["tune", "--bank-limit", "95", "--json"]) == 2
    assert main(["tune", "--bounds", "k=1", "--json"]) == 2


def test_the_same_seed_gives_the_same_gains():
    kwargs = dict(settle_by=6.0, duration=8.0, seed=3, popsize=3, maxiter=2, dt=5e-3, check=False)
    cases = scenario_set([START], [WIND])
    a = tune(PATH, "gvf", cases, Model(10.0, *WIND), **kwargs)
    b = tune(PATH, "gvf", cases, Model(10.0, *WIND), **kwargs)
    assert a.gains == b.gains
    assert [h["best_cost"] for h in a.history] == [h["best_cost"] for h in b.history]
    assert len(a.history) >= 2 and a.history[0]["candidates"] == 6  # popsize x 2 gains, the whole population in one batch
    payload = a.to_dict()
    assert set(payload) >= {"gains", "scenarios", "history"}
    json.dumps(payload, allow_nan=False)


def test_tuned_gains_settle_by_the_time_within_the_bank_limit_when_reflown_by_simulate(capsys):
    common = ["--path", PATH, "--start=-100,-20,90", "--airspeed", "10", "--wind", "5,30", "--bank-limit", "45"]
    assert (
        main(["tune", "--law", "proposed", *common, "--settle-by", "6", "--seed", "1", "--popsize", "6", "--maxiter", "12", "--json"]) == 0
    )
    tuned = json.loads(capsys.readouterr().out)
    assert tuned["verified"]
    params = [f"--param={k}={v!r}" for k, v in tuned["gains"].items()]
    assert main(["simulate", "--law", "proposed", *common, *params, "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["settled"] and run["settling_time_s"] <= 6.0
    assert run["peak_bank_deg"] <= 45.0 + 0.01
    assert main(["simulate", "--law", "proposed", *common, "--json"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert run["control_effort"] < paper["control_effort"]
    assert run["control_effort"] == pytest.approx(tuned["scenarios"][0]["control_effort"], rel=1e-9)


def test_the_tuned_study_writes_its_rows_fronts_and_figure(tmp_path):
    from acvf_design.studies.catalog import run_study
    from acvf_design.studies.tuned import Budget

    budget = Budget(popsize=2, maxiter=1, dt=5e-3)
    result = run_study(
        "tuned", out=tmp_path, cases=[("table1", 6.0, (8.0,))], laws=["gvf"], budget=budget, ocp=False, fronts=True, duration=10.0
    )
    result.close()
    data = json.loads((tmp_path / "tuned.json").read_text())
    item = data["scenarios"]["table1"]
    (row,) = item["rows"]
    assert row["law"] == "gvf" and set(row["gains"]) == {"k_e", "k_n"}
    assert row["paper_gains"] == {"k_e": 1.0, "k_n": 1.0}
    assert [p["settle_by_s"] for p in item["fronts"]["gvf"]] == [6.0, 8.0]
    assert item["ocp_front"] == [] and row["effort_over_best_found"] is None
    assert (tmp_path / "tuned_front_table1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_chunks_hold_whole_kernel_blocks_of_runs():
    from acvf_design.analysis.tune.distributed import chunk_candidates

    for candidates, scenarios, workers in ((30, 1, 2), (30, 4, 2), (200, 6, 3), (7, 64, 8), (1000, 3, 1)):
        size = chunk_candidates(candidates, scenarios, workers)
        assert (size * scenarios) % 64 == 0  # every chunk but the last is whole blocks of 64 runs
        assert size >= 1 and (size >= candidates or size * scenarios >= 64)


def test_chunks_of_whole_blocks_cost_what_one_batch_costs_to_the_bit():
    from acvf_design.analysis.tune.distributed import chunk_candidates, concatenate, evaluate_chunk

    d = derive(PATH, "proposed")
    cases = scenario_set([START, (-80.0, 10.0, 0.3)], [WIND, (3.0, 1.0)])
    problem = TuneProblem(d, cases, Model(10.0, *WIND), settle_by=6.0, bank_limit=math.radians(45.0), duration=6.0, dt=1e-2)
    rng = np.random.default_rng(1)
    m = 37
    gains = {"k": 10 ** rng.uniform(-2, 0, m), "eta": 10 ** rng.uniform(-1, 1, m), "eps": 10 ** rng.uniform(-1, 1, m)}
    size = chunk_candidates(m, len(cases), workers=2)
    assert size == 16  # 4 scenarios: 16 candidates are one block of 64 runs
    parts = [evaluate_chunk(problem, {k: v[lo : lo + size] for k, v in gains.items()}) for lo in range(0, m, size)]
    chunked, whole = concatenate(parts), evaluate(problem, gains)
    for name in ("cost", "scenario_cost", "effort", "settling_time", "peak_bank", "violation"):
        assert np.array_equal(getattr(chunked, name), getattr(whole, name), equal_nan=True), name
    assert np.array_equal(chunked.feasible, whole.feasible) and chunked.bank_source == whole.bank_source


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_costs_and_gains_as_one_local_batch():
    """Chunks of whole kernel blocks on two worker processes: the costs equal to the bit, so the same seed tunes the same gains."""
    distributed = pytest.importorskip("distributed")
    from acvf_design.analysis.tune.distributed import DaskEvaluator

    d = derive(PATH, "proposed")
    cases = scenario_set([START, (-80.0, 10.0, 0.3)], [WIND, (3.0, 1.0)])  # 4 scenarios: chunks of 16 candidates
    model = Model(10.0, *WIND)
    problem = TuneProblem(d, cases, model, settle_by=6.0, bank_limit=math.radians(45.0), duration=8.0, dt=5e-3)
    rng = np.random.default_rng(0)
    m = 37  # not whole chunks: the last one is partial
    gains = {"k": 10 ** rng.uniform(-2, 0, m), "eta": 10 ** rng.uniform(-1, 1, m), "eps": 10 ** rng.uniform(-1, 1, m)}
    kwargs = dict(settle_by=6.0, duration=8.0, seed=3, popsize=8, maxiter=3, dt=5e-3, check=False)
    local = tune(PATH, "proposed", cases, model, **kwargs)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", protocol="tcp://", dashboard_address=None
    ) as cluster:
        remote = DaskEvaluator(problem, cluster.scheduler_address, timeout=30.0)
        try:
            chunked, whole = remote(gains), evaluate(problem, gains)
            assert remote.tasks == 3 and remote.workers == 2
        finally:
            remote.close()
        dask = tune(PATH, "proposed", cases, model, scheduler=cluster.scheduler_address, **kwargs)
    for name in ("cost", "scenario_cost", "effort", "settling_time", "peak_bank", "violation", "feasible"):
        assert np.array_equal(getattr(chunked, name), getattr(whole, name), equal_nan=name != "feasible"), name
    assert dask.gains == local.gains and dask.cost == local.cost and dask.evaluations == local.evaluations
    assert [h["best_cost"] for h in dask.history] == [h["best_cost"] for h in local.history]
    assert dask.problem["evaluated_on"]["tasks"] >= 2 * len(dask.history) and local.problem["evaluated_on"]["scheduler"] is None


def test_an_unreachable_scheduler_is_a_one_line_error(capsys):
    pytest.importorskip("distributed")
    started = time.perf_counter()
    code = main(["tune", "--maxiter", "1", "--popsize", "2", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "2", "--json"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("acvf: error: cannot reach the Dask scheduler at tcp://127.0.0.1:9") and "\n" not in err
    assert time.perf_counter() - started < 30


def test_tune_with_a_roll_lag_and_a_band_returns_gains_that_meet_them(capsys):
    from acvf_design.sim.simulate import simulate

    assert (
        main(
            [
                "tune",
                "--roll-tau",
                "0.35",
                "--band",
                "1",
                "--bank-limit",
                "60",
                "--popsize",
                "4",
                "--maxiter",
                "3",
                "--dt",
                "0.005",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["problem"]["band_m"] == 1.0 and out["problem"]["roll_tau_s"] == 0.35 and out["tuned_summary"]["meets_constraints"]
    # flown again here, on its own: the lagged model, the 1 m band, the default 6 s settle-by and the 60 deg limit
    model = Model(10.0, 5.0, math.radians(30.0), bank_limit=math.radians(60.0), roll_tau=0.35)
    run = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), model, out["gains"], duration=15.0, band=1.0, record_dt=1.0)
    assert run.metrics.settled and run.metrics.settling_time_s <= 6.0 and run.metrics.peak_bank_deg <= 60.0 + 1e-6
