"""The minimum-effort optimal-control bound (acvf_design.analysis.ocp, acvf_design.studies.ocp_gap, ``acvf ocp``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from acvf_design.analysis.ocp import (
    REPLAY_BAND_TOLERANCE,
    OcpProblem,
    Transcription,
    law_runs,
    ocp_benchmark,
    solve_ocp,
)
from acvf_design.commands.cli import main
from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.paths.language import parse_path
from acvf_design.sim.model import Model, ground_speed
from acvf_design.sim.simulate import HISTORY_KEYS, TABLE1_START
from acvf_design.studies.ocp_gap import gap_study, pareto_front, table1_scenario

TABLE1_PATH = "10*sin(0.05*x)"
TABLE1_MODEL = Model.from_degrees(10.0, 5.0, 30.0)
#: Just after the proposed law's settling time (4.2479 s), so that its run is a feasible point.
SETTLE_BY = 4.25
#: Slack for "the law's run is a feasible point of the discretised problem": its trajectory is not
#: exactly one of piecewise-constant course rates, so it is feasible up to the discretisation (0.5 %).
DISCRETISATION_SLACK = 5e-3
IPOPT_STATUSES = ("Infeasible_Problem_Detected", "Maximum_Iterations_Exceeded", "Restoration_Failed", "error")


#: RK4 step of the laws' runs in these tests: 2 ms halves their cost; each law's effort is that of its own run.
LAW_DT = 2e-3


@pytest.fixture(scope="module")
def table1_runs():
    """Every registered law flown on Table I (the warm starts)."""
    return law_runs(TABLE1_PATH, TABLE1_START, TABLE1_MODEL, 15.0, dt=LAW_DT)


@pytest.fixture(scope="module")
def table1_result(table1_runs):
    """N = 375 (h = 0.04 s) and its 2N check at 750."""
    problem = OcpProblem(TABLE1_PATH, SETTLE_BY, TABLE1_START, TABLE1_MODEL, 15.0, 375)
    return solve_ocp(problem, runs=table1_runs, perturbations=0, refine=True)


def test_table1_bound_below_proposed_and_converged_in_n(table1_result, table1_runs):
    r = table1_result
    assert r.solver_status == "Solve_Succeeded"
    proposed = next(run for run in table1_runs if run.law == "proposed").sim
    assert r.effort_lower_bound < proposed.metrics.control_effort
    assert r.refinement is not None and r.refinement["bound"] is not None
    assert r.refinement["intervals"] == 750
    assert r.refinement["rel_diff"] < 5e-3
    ok = [s for s in r.starts if s.success]
    assert r.effort_lower_bound == min(s.objective for s in ok)
    assert r.best_start in {s.label for s in ok}


def test_bound_below_every_law_that_settles_in_time(table1_result):
    r = table1_result
    qualifying = [g for g in r.laws if g.settles_by_deadline]
    assert "proposed" in {g.law for g in qualifying}
    for g in qualifying:
        assert g.settling_time_s <= SETTLE_BY
        assert r.effort_lower_bound <= g.control_effort * (1 + DISCRETISATION_SLACK), g.law
        assert g.ratio_to_bound == pytest.approx(g.control_effort / r.effort_lower_bound)


def test_optimum_is_a_simresult_on_the_same_model_and_path(table1_result):
    r = table1_result
    traj = r.trajectory
    h = traj.history
    assert set(h) == set(HISTORY_KEYS)
    assert traj.law == "ocp" and traj.path == TABLE1_PATH
    # The replay's effort is the bound (finer RK4 of the same controls).
    assert traj.metrics.control_effort == pytest.approx(r.effort_lower_bound, rel=1e-4)
    assert traj.metrics.settled and traj.metrics.settling_time_s <= SETTLE_BY + 1e-9
    assert r.max_band_excursion_m <= 0.2 + REPLAY_BAND_TOLERANCE
    # e is the path's error map, f(x) - y, evaluated here independently with NumPy.
    f = parse_path(TABLE1_PATH).evaluate(h["x"])["f"]
    np.testing.assert_allclose(h["e"], f - h["y"], atol=1e-9)
    # The kinematics are the simulator's: dx/dt = v_g cos chi with v_g from the wind triangle.
    wx, wy = TABLE1_MODEL.wind
    v_g = ground_speed(h["chi"], TABLE1_MODEL.airspeed, wx, wy)
    np.testing.assert_allclose(h["v_g"], v_g, rtol=1e-12)
    dt = traj.dt
    np.testing.assert_allclose(np.diff(h["x"]) / dt, (v_g * np.cos(h["chi"]))[:-1], atol=0.05)
    np.testing.assert_allclose(np.diff(h["y"]) / dt, (v_g * np.sin(h["chi"]))[:-1], atol=0.05)
    np.testing.assert_allclose(h["a_u"], h["v_g"] * h["chi_dot"], rtol=1e-12)
    # It flies the path forward after t_s, and starts where asked.
    after = h["t"] >= SETTLE_BY
    assert np.all(np.cos(h["chi"][after] - h["chi_t"][after]) > 0)
    assert (h["x"][0], h["y"][0], h["chi"][0]) == pytest.approx(TABLE1_START)
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["effort_lower_bound"] == r.effort_lower_bound and "not a certified minimum" in d["bound_kind"]


@pytest.mark.parametrize(
    ("settle_by", "model"),
    [
        (1.0, TABLE1_MODEL),  # 29.6 m from the path at <= 15 m/s: cannot arrive in 1 s
        (5.0, Model.from_degrees(10.0, 5.0, 30.0, a_max=0.5)),  # |chi_dot| <= 0.1 rad/s: turns < 29 deg by 5 s
    ],
    ids=["settle-by-too-short", "a_max-too-small"],
)
def test_infeasible_request_is_an_error_not_a_number(settle_by, model):
    problem = OcpProblem(TABLE1_PATH, settle_by, TABLE1_START, model, 15.0, 150)
    with pytest.raises(InfeasibleError) as info:
        solve_ocp(problem, laws=["proposed"], perturbations=1, refine=False, max_iter=80)
    message = str(info.value)
    assert "\n" not in message and "infeasible" in message
    assert any(status in message for status in IPOPT_STATUSES)
    assert "perturbed start(s) not tried" in message


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"settle_by": 0.0}, "positive"),
        ({"settle_by": -2.0}, "positive"),
        ({"settle_by": math.nan}, "finite"),
        ({"settle_by": 15.0}, "shorter than the horizon"),
        ({"settle_by": 20.0}, "shorter than the horizon"),
        ({"settle_by": 4.0, "intervals": 1}, "intervals"),
        ({"settle_by": 4.0, "intervals": True}, "intervals"),
        ({"settle_by": 4.0, "horizon": -1.0}, "horizon"),
        ({"settle_by": 4.0, "band": 0.0}, "band"),
    ],
)
def test_bad_requests_are_parameter_errors(kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        OcpProblem(TABLE1_PATH, **kwargs)


def test_failing_law_is_skipped_and_perturbed_starts_recorded():
    problem = OcpProblem(TABLE1_PATH, SETTLE_BY, TABLE1_START, TABLE1_MODEL, 15.0, 150)
    r = solve_ocp(problem, laws=["proposed", "no-such-law"], perturbations=2, refine=False)
    assert "no-such-law" in r.skipped_laws and "unknown law" in r.skipped_laws["no-such-law"]
    assert [s.label for s in r.starts] == ["proposed", "proposed+perturbed#1", "proposed+perturbed#2"]
    assert r.effort_lower_bound == min(s.objective for s in r.starts if s.success)
    assert [g.law for g in r.laws] == ["proposed"]


def test_transcription_is_reused_only_for_the_same_problem():
    spec = parse_path(TABLE1_PATH)
    tr = Transcription(spec, TABLE1_MODEL, 15.0, 150)
    other = OcpProblem("0.008*x**2", 6.0, TABLE1_START, TABLE1_MODEL, 15.0, 150)
    with pytest.raises(ParameterError, match="another path"):
        solve_ocp(other, runs=[], transcription=tr)


def test_error_map_follows_the_path_parabola():
    path = "0.008*x**2"
    problem = OcpProblem(path, 8.0, TABLE1_START, TABLE1_MODEL, 15.0, 150)
    r = solve_ocp(problem, laws=["proposed"], perturbations=0, refine=False)
    h = r.trajectory.history
    f = parse_path(path).evaluate(h["x"])["f"]
    np.testing.assert_allclose(h["e"], f - h["y"], atol=1e-9)
    assert r.max_band_excursion_m <= 0.2 + REPLAY_BAND_TOLERANCE
    (proposed,) = r.laws
    if proposed.settles_by_deadline:
        assert r.effort_lower_bound <= proposed.control_effort * (1 + DISCRETISATION_SLACK)


def test_front_is_non_increasing_and_below_the_laws(table1_runs):
    runs = [run for run in table1_runs if run.law in ("proposed", "nelson")]
    times = [3.0, SETTLE_BY, 8.0, 12.0]
    front = pareto_front(table1_scenario(), times, runs, intervals=150)
    assert [p.settle_by for p in front] == times
    bounds = [p.bound for p in front]
    assert all(b is not None for b in bounds)
    assert all(later <= earlier * (1 + 1e-9) for earlier, later in zip(bounds, bounds[1:], strict=False))
    assert bounds[0] > 1.5 * bounds[-1]  # settling sooner costs more
    for run in runs:
        m = run.sim.metrics
        for p in front:
            if m.settled and m.settling_time_s <= p.settle_by:
                assert p.bound <= m.control_effort * (1 + DISCRETISATION_SLACK)


def test_gap_study_puts_each_law_beside_its_own_bound():
    study = gap_study(table1_scenario(), intervals=150, laws=["proposed", "nelson"], fractions=(0.4, 0.8), show_progress=False)
    grid = [p.settle_by for p in study.front]
    for row in study.rows:
        assert row.settled and row.settling_time_s in grid
        assert row.ratio == pytest.approx(row.control_effort / row.bound_at_settling)
        assert row.ratio >= 1 - DISCRETISATION_SLACK
    json.dumps(study.to_dict(), allow_nan=False)
    fig = study.plot()
    assert len(fig.axes[0].lines) == 1 + len(study.rows)


def test_benchmark_reports_times_and_the_bound():
    b = ocp_benchmark(intervals=150, repeats=2)
    assert b["solver_status"] == "Solve_Succeeded"
    assert b["build_time_s"]["min"] > 0 and b["solve_time_s"]["min"] > 0
    assert b["build_plus_solve_s"]["median"] >= b["solve_time_s"]["median"]
    assert 0 < b["effort_lower_bound"] < 342.75


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


def test_cli_ocp_json(capsys):
    args = ["ocp", "--settle-by", "4.25", "--laws", "proposed", "--intervals", "150", "--perturbations", "0", "--dt", "0.002", "--json"]
    assert main(args) == 0
    out = _strict_json(capsys.readouterr().out)
    for key in ("effort_lower_bound", "solver_status", "solve_time_s", "build_time_s", "best_start", "discretisation", "laws"):
        assert key in out
    assert out["solver_status"] == "Solve_Succeeded"
    assert out["discretisation"]["intervals"] == 300 and out["discretisation"]["rel_diff"] < 5e-3
    assert out["law"]["law"] == "proposed" and out["law"]["control_effort"] > out["effort_lower_bound"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--settle-by", "1"], "infeasible"),
        (["--settle-by", "0"], "positive"),
        (["--settle-by", "15"], "shorter than the horizon"),
        (["--settle-by", "4", "--laws", "proposed,bogus"], "unknown law"),
        (["--settle-by", "4", "--intervals", "1"], "intervals"),
    ],
)
def test_cli_ocp_bad_input_is_one_line(capsys, extra, needle):
    base = ["ocp", "--laws", "proposed", "--intervals", "150", "--perturbations", "0", "--no-refine", "--dt", "0.002"]
    assert main([*base, *extra, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acvf: error:") and needle in lines[0]


def test_parametric_path_adds_a_closest_point_parameter_per_node():
    """A parametric curve's error needs w* per node (a decision variable); here placed from the states (tests/test_curves_phase2.py solves it)."""
    spec = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 6.283185307179586]")
    tr = Transcription(spec, TABLE1_MODEL, 15.0, 150)
    assert tr.n_w == 3 * 151 + 150 + 151
    states, _ = tr.rollout((0.0, -80.0, 0.0), np.full(150, 0.05))
    w = tr.pack(states, np.full(150, 0.05))
    back, controls = tr.unpack(w)
    np.testing.assert_array_equal(back, states)
    np.testing.assert_array_equal(controls, np.full(150, 0.05))
    curve_w = tr.unpack_curve(w)
    radius = np.hypot(states[0], states[1])
    np.testing.assert_allclose(np.cos(curve_w), states[0] / radius, atol=1e-9)  # the closest point is at the polar angle
    np.testing.assert_allclose(np.sin(curve_w), states[1] / radius, atol=1e-9)
    e, chi_t = tr.path_values(states)
    np.testing.assert_allclose(e, radius - 50.0, atol=1e-9)
    assert Transcription(parse_path(TABLE1_PATH), TABLE1_MODEL, 15.0, 150).unpack_curve(w) is None
