"""The minimum-effort optimal-control bound (acvf_design.analysis.ocp, acvf_design.studies.ocp_gap, ``acvf ocp``)."""

from __future__ import annotations

import json
import math
import os
import time
from collections import OrderedDict

import numpy as np
import pytest
from cli_checks import json_error

from acvf_design.analysis.ocp import (
    OcpProblem,
    StoppingRule,
    Transcription,
    law_runs,
    multistart_benchmark,
    ocp_benchmark,
    solve_ocp,
)
from acvf_design.analysis.ocp.multistart import best_index
from acvf_design.analysis.ocp.pool import WorkerPool, _solve_task, resolve_jobs
from acvf_design.analysis.ocp.transcription import REPLAY_BAND_TOLERANCE, SolveOutcome
from acvf_design.commands.cli import main
from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.paths import parse_path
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
    assert r.effort_best_found < proposed.metrics.control_effort
    assert r.refinement is not None and r.refinement["bound"] is not None
    assert r.refinement["intervals"] == 750
    assert r.refinement["rel_diff"] < 5e-3
    ok = [s for s in r.starts if s.success]
    assert r.effort_best_found == min(s.objective for s in ok)
    assert r.best_start in {s.label for s in ok}


def test_bound_below_every_law_that_settles_in_time(table1_result):
    r = table1_result
    qualifying = [g for g in r.laws if g.settles_by_deadline]
    assert "proposed" in {g.law for g in qualifying}
    for g in qualifying:
        assert g.settling_time_s <= SETTLE_BY
        assert r.effort_best_found <= g.control_effort * (1 + DISCRETISATION_SLACK), g.law
        assert g.ratio_to_best_found == pytest.approx(g.control_effort / r.effort_best_found)


def test_optimum_is_a_simresult_on_the_same_model_and_path(table1_result):
    r = table1_result
    traj = r.trajectory
    h = traj.history
    assert set(h) == set(HISTORY_KEYS)
    assert traj.law == "ocp" and traj.path == TABLE1_PATH
    # The replay's effort is the bound (finer RK4 of the same controls).
    assert traj.metrics.control_effort == pytest.approx(r.effort_best_found, rel=1e-4)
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
    assert d["effort_best_found"] == r.effort_best_found and "not a certified minimum" in d["bound_kind"]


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
    assert [s.label for s in r.starts] == ["proposed", "proposed+held", "proposed+perturbed#1", "proposed+perturbed#2"]
    assert r.effort_best_found == min(s.objective for s in r.starts if s.success)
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
        assert r.effort_best_found <= proposed.control_effort * (1 + DISCRETISATION_SLACK)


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


def test_benchmark_reports_times_and_the_bound(table1_runs):
    b = ocp_benchmark(intervals=150, repeats=2)
    assert b["solver_status"] == "Solve_Succeeded"
    assert b["build_time_s"]["min"] > 0 and b["solve_time_s"]["min"] > 0
    assert b["build_plus_solve_s"]["median"] >= b["solve_time_s"]["median"]
    # Every law the simulator flies into the band by the benchmark's settle-by time is a feasible point
    # of the problem (up to the discretisation), so its effort is an upper bound on the minimum.
    settle_by = b["settle_by_s"]
    feasible = [r.sim.metrics.control_effort for r in table1_runs if r.sim is not None and _settles_by(r.sim.metrics, settle_by)]
    assert feasible, "no law settles by the benchmark's settle-by time"
    assert 0 < b["effort_best_found"] <= min(feasible) * (1 + DISCRETISATION_SLACK)


def _settles_by(metrics, settle_by):
    return bool(metrics.settled and metrics.settling_time_s is not None and metrics.settling_time_s <= settle_by)


def _ground_speed(chi, airspeed, wind_speed, wind_direction):
    """The wind triangle, written out here: the ground speed along course ``chi``."""
    wx, wy = wind_speed * math.cos(wind_direction), wind_speed * math.sin(wind_direction)
    along = wx * math.cos(chi) + wy * math.sin(chi)
    cross = -wx * math.sin(chi) + wy * math.cos(chi)
    return along + math.sqrt(airspeed**2 - cross**2)


def test_bound_is_the_effort_of_its_controls_integrated_independently(table1_result):
    """The returned course rates, flown with SciPy's DOP853 on the kinematic model, give the bound, its nodes and its band."""
    from scipy.integrate import solve_ivp

    r = table1_result
    p = r.problem
    h = p.horizon / p.intervals
    args = (p.model.airspeed, p.model.wind_speed, p.model.wind_direction)
    z = np.array([*p.start, 0.0])  # x, y, chi and the effort
    nodes = [z[:3].copy()]
    for u in r.controls:

        def rhs(_t, z, u=u):
            v_g = _ground_speed(z[2], *args)
            return [v_g * math.cos(z[2]), v_g * math.sin(z[2]), u, (v_g * u) ** 2]

        z = solve_ivp(rhs, (0.0, h), z, method="DOP853", rtol=1e-11, atol=1e-11).y[:, -1]
        nodes.append(z[:3].copy())
    nodes = np.array(nodes).T
    # The effort integral of the controls is the bound (one RK4 step per 0.04 s interval: agreement to ~1e-10).
    assert z[3] == pytest.approx(r.effort_best_found, rel=1e-8)
    # The NLP's node states are the flown trajectory (shooting defects closed).
    np.testing.assert_allclose(nodes, r.states, atol=1e-6)
    # The band holds at every node from t_s on, with e = f(x) - y written out here.
    t = np.linspace(0.0, p.horizon, p.intervals + 1)
    e = 10.0 * np.sin(0.05 * nodes[0]) - nodes[1]
    assert np.max(np.abs(e[t >= p.settle_by])) <= p.band + 1e-5
    assert np.max(np.abs(e[t < p.settle_by])) > p.band  # it starts outside the band, so the constraint is what bites


def test_transcription_step_is_rk4_with_the_effort_as_a_quadrature():
    """The shooting step against RK4 and its quadrature written out here (NumPy)."""
    tr = Transcription(parse_path(TABLE1_PATH), TABLE1_MODEL, 15.0, 10)
    args = (TABLE1_MODEL.airspeed, TABLE1_MODEL.wind_speed, TABLE1_MODEL.wind_direction)
    s, u, dt = np.array([3.0, -2.0, 0.7]), 0.3, 0.05

    def f(state):
        v_g = _ground_speed(state[2], *args)
        return np.array([v_g * math.cos(state[2]), v_g * math.sin(state[2]), u]), (v_g * u) ** 2

    k1, q1 = f(s)
    k2, q2 = f(s + dt / 2 * k1)
    k3, q3 = f(s + dt / 2 * k2)
    k4, q4 = f(s + dt * k3)
    s_next, q = tr.step(s, u, dt)
    np.testing.assert_allclose(np.asarray(s_next).ravel(), s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), rtol=1e-14, atol=1e-14)
    assert float(q) == pytest.approx(dt / 6 * (q1 + 2 * q2 + 2 * q3 + q4), rel=1e-14)


@pytest.mark.parametrize(
    "path",
    [TABLE1_PATH, "implicit: x**2 + y**2 - 2500", "parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"],
    ids=["explicit", "implicit", "parametric"],
)
def test_library_default_horizon_is_the_paths(path):
    spec = parse_path(path)
    assert OcpProblem(path, 4.0).horizon == spec.default_duration_s == (15.0 if spec.kind == "explicit" else 30.0)
    assert OcpProblem(spec, 4.0).horizon == spec.default_duration_s
    assert OcpProblem(path, 4.0, horizon=12.0).horizon == 12.0
    problem = OcpProblem(path, 4.0)
    assert problem.spec is problem.spec and problem.spec.text == spec.text  # parsed once
    with pytest.raises(ParameterError, match="shorter than the horizon"):
        OcpProblem(path, spec.default_duration_s)


def test_law_runs_default_horizon_is_the_paths():
    (run,) = law_runs("implicit: x**2 + y**2 - 2500", (70.0, 20.0, math.pi), Model(), laws=["proposed"], dt=0.01)
    assert run.sim is not None and run.sim.history["t"][-1] == pytest.approx(30.0)


def test_result_repr_is_short_and_plot_keeps_the_backend(table1_result):
    import matplotlib

    r = table1_result
    text = repr(r)
    assert "\n" not in text and len(text) < 300 and "array" not in text
    assert f"{r.effort_best_found:.6g}" in text and r.best_start in text
    backend = matplotlib.get_backend()
    fig = r.plot()
    assert matplotlib.get_backend() == backend
    (line,) = [ln for ln in fig.axes[0].lines if len(ln.get_xdata()) > 2]
    np.testing.assert_array_equal(line.get_ydata(), r.trajectory.history["a_u"])
    assert r.plot(ax=fig.axes[0]) is fig
    fig.clf()


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


def test_cli_ocp_json(capsys, table1_result):
    args = ["ocp", "--settle-by", "4.25", "--laws", "proposed", "--intervals", "150", "--perturbations", "0", "--dt", "0.002", "--json"]
    assert main(args) == 0
    out = _strict_json(capsys.readouterr().out)
    assert list(out) == [*table1_result.to_dict(), "law"]  # the CLI prints the result's to_dict() and the --law's row
    for key in ("effort_best_found", "solver_status", "solve_time_s", "build_time_s", "best_start", "discretisation", "laws"):
        assert key in out
    assert out["solver_status"] == "Solve_Succeeded"
    assert out["discretisation"]["intervals"] == 300 and out["discretisation"]["rel_diff"] < 5e-3
    assert out["law"]["law"] == "proposed" and out["law"]["control_effort"] > out["effort_best_found"]


def test_cli_ocp_default_horizon_is_the_librarys(capsys):
    path = "implicit: x**2 + y**2 - 2500"
    args = ["ocp", "--path", path, "--start=70,20,180", "--laws", "proposed", "--intervals", "150", "--perturbations", "0"]
    assert main([*args, "--no-refine", "--dt", "0.01", "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    assert out["horizon_s"] == parse_path(path).default_duration_s == OcpProblem(path, 4.0).horizon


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
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acvf: error:") and needle in lines[0]
    assert json_error(captured.out, lines[0])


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


# --- the multi-start: stopping rule, order, processes -------------------------------------------------


def _outcome(label, objective, success=True):
    return SolveOutcome(label, "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded", success, objective, 10, 0.1, 0.0)


def test_stopping_rule_counts_laws_not_copies_and_asks_more_once_optima_differ():
    rule = StoppingRule(agreement=3, agreement_several_optima=5, rtol=1e-6, min_starts=4)
    same = [_outcome("a", 100.0), _outcome("a+perturbed#1", 100.0), _outcome("b", 100.00001), _outcome("c", 50.0, success=False)]
    assert rule.agreeing_families(same) == 2  # a and its copy are one law
    assert not rule.met(same)
    agreed = [*same, _outcome("d", 100.0 - 1e-5)]
    assert rule.agreeing_families(agreed) == 3 and rule.met(agreed)
    assert not rule.met(agreed[:3] + [_outcome("d", 100.0)][:0])  # fewer than min_starts: never
    # A converged start at a worse local optimum: the best must now be reached by 5 laws.
    rough = [*agreed, _outcome("e", 130.0)]
    assert rule.several_optima(rough) and rule.required(rough) == 5 and not rule.met(rough)
    assert rule.met([*rough, _outcome("f", 100.0), _outcome("g", 100.0)])
    # Ties go to the earliest start; nothing converged is no best.
    assert best_index([_outcome("a", 7.0), _outcome("b", 7.0), _outcome("c", 7.5)]) == 0
    assert best_index([_outcome("a", 7.0, success=False)]) is None
    assert "3 different laws" in rule.describe() and "5 once" in rule.describe()
    # A law's held-course start counts as that law, like its perturbed copies.
    held = [_outcome("a", 100.0), _outcome("a+held", 100.0), _outcome("a+perturbed#1", 100.0), _outcome("b+held", 100.0)]
    assert rule.agreeing_families(held) == 2
    for bad in ({"agreement": 0}, {"agreement": 3, "agreement_several_optima": 2}, {"min_starts": 0}, {"rtol": -1.0}):
        with pytest.raises(ParameterError):
            StoppingRule(**bad)


class _ScrambledPool:
    """Solves in this process, as a worker would (from the packed description), but answers last-in first-out."""

    def __init__(self, processes):
        self.processes = processes
        self.cache = OrderedDict()
        self.pending = []
        self.answered = []

    def prepare(self, description):
        pass

    def idle(self):
        return self.processes - len(self.pending)

    def solve(self, description, w0, bounds, label):
        key, data = description
        task_id = len(self.answered) + len(self.pending)
        self.pending.append((task_id, _solve_task(self.cache, (key, data, w0, bounds, label))))
        return task_id

    def results(self):
        task_id, outcome = self.pending.pop()  # the newest first
        self.answered.append(task_id)
        return [(task_id, True, outcome)]

    def forget(self):
        self.pending.clear()


#: Non-convex cases: from each, some start converges to a clearly worse local optimum than the best.
#: "facing-away" starts Table I's vehicle facing away from the path (npfg's run leads to a worse optimum);
#: "worse-first" plans that start first; "sinusoid" is a steeper, faster sinusoid from Table I's start,
#: where most laws' runs lead to optima ten times worse than the best.
NONCONVEX = {
    "facing-away": ("10*sin(0.05*x)", (-100.0, -20.0, math.radians(-90.0)), 4.25, ["proposed", "nelson", "lqr", "arcsine", "npfg"], 1),
    "worse-first": ("10*sin(0.05*x)", (-100.0, -20.0, math.radians(-90.0)), 4.25, ["npfg", "proposed", "nelson", "lqr"], 1),
    "sinusoid": ("30*sin(0.1*x)", (-100.0, -20.0, math.radians(90.0)), 8.0, ["proposed", "nelson", "arcsine", "lqr", "gvf"], 0),
}


@pytest.fixture(scope="module")
def nonconvex_runs():
    """Each case's law runs, each law flown once per path and start (5 ms steps)."""
    flown = {}
    for path, start, _, laws, _ in NONCONVEX.values():
        have = flown.setdefault((path, start), {})
        missing = [law for law in laws if law not in have]
        have.update({run.law: run for run in law_runs(path, start, TABLE1_MODEL, 15.0, missing, dt=5e-3)})
    return {name: [flown[path, start][law] for law in laws] for name, (path, start, _, laws, _) in NONCONVEX.items()}


def _nonconvex(name, runs, **kwargs):
    path, start, settle_by, _, perturbations = NONCONVEX[name]
    problem = OcpProblem(path, settle_by, start, TABLE1_MODEL, 15.0, 60)
    return solve_ocp(problem, runs=runs[name], perturbations=perturbations, refine=False, **kwargs)


@pytest.mark.parametrize("name", list(NONCONVEX))
def test_early_stopped_parallel_multistart_finds_the_full_multistarts_best(name, nonconvex_runs):
    full = _nonconvex(name, nonconvex_runs, stopping=None)
    assert full.starts_run == full.starts_planned and full.stopping_rule == "every planned start (no early stop)"
    converged = [s.objective for s in full.starts if s.success]
    assert max(converged) > 1.05 * full.effort_best_found  # the case is non-convex: a start stopped clearly worse
    parallel = _nonconvex(name, nonconvex_runs, jobs=2)
    assert parallel.jobs == 2 and parallel.starts_run <= parallel.starts_planned == full.starts_planned
    assert parallel.effort_best_found == pytest.approx(full.effort_best_found, rel=1e-6)
    assert "different laws" in parallel.stopping_rule and parallel.multistart_wall_time_s > 0
    # The processes change nothing: the parallel run's starts are the first of the full plan's, solved alike.
    n = parallel.starts_run
    assert [(s.label, s.objective) for s in parallel.starts] == [(s.label, s.objective) for s in full.starts[:n]]
    if parallel.best_start in {s.label for s in full.starts[:n]}:
        assert parallel.best_start == min(full.starts[:n], key=lambda s: s.objective if s.success else math.inf).label
    d = parallel.to_dict()
    assert (d["starts_run"], d["starts_planned"]) == (parallel.starts_run, parallel.starts_planned)
    assert d["stopping_rule"] == parallel.stopping_rule


#: Non-convex cases where the laws' runs turn onto the path at once and stop at a worse optimum than a start
#: that joins it later: "cubic-valley" (a held course cuts across the cubic's valley: every law's own run and
#: perturbed copy stops near 218 m²/s³, the held-course starts near 34.6) and "facing-west" (Table I's path
#: from above it, heading away: optima at about 165, 185 and 580, the held-course starts at the worse ones).
LATE_JOIN = {
    "cubic-valley": ("0.0005*x**3 - 0.05*x**2 + 0.5*x", (0.0, 50.0, 0.0), 30.0, 20.0, 45.0, 75),
    "facing-west": ("10*sin(0.05*x)", (0.0, 30.0, math.pi), 20.0, 10.0, None, 80),
}
#: Six laws, so that the rule's six agreeing laws once optima differ can be met before the plan's end.
LATE_JOIN_LAWS = ["proposed", "proposed-sign", "nelson", "arcsine", "gvf", "lqr"]


def _late_join(name, **kwargs):
    path, start, horizon, settle_by, bank, intervals = LATE_JOIN[name]
    model = Model.from_degrees(10.0, 5.0, 30.0, bank_limit_deg=bank)
    runs = law_runs(path, start, model, horizon, LATE_JOIN_LAWS, dt=5e-3)
    problem = OcpProblem(path, settle_by, start, model, horizon, intervals)
    return solve_ocp(problem, runs=runs, refine=False, jobs=2, **kwargs)


@pytest.mark.parametrize("name", ["cubic-valley", pytest.param("facing-west", marks=pytest.mark.slow)])
def test_early_stop_finds_the_full_multistarts_best_where_the_laws_join_the_path_too_early(name):
    full = _late_join(name, stopping=None)
    stopped = _late_join(name)
    best = full.effort_best_found
    converged = [s for s in full.starts if s.success]
    assert max(s.objective for s in converged) > 1.05 * best  # non-convex: some start stopped clearly worse
    assert stopped.effort_best_found == pytest.approx(best, rel=1e-6)
    n = stopped.starts_run
    assert [(s.label, s.objective) for s in stopped.starts] == [(s.label, s.objective) for s in full.starts[:n]]
    if name == "cubic-valley":
        # Only held-course starts find the best: the rule stops early, and only after one of them.
        assert all(s.objective > 1.05 * best for s in converged if "+held" not in s.label)
        assert stopped.starts_run < stopped.starts_planned and "+held" in stopped.best_start
        without = _late_join(name, hold=None)
        assert without.effort_best_found > 1.05 * best  # what the plan without them reports
    with pytest.raises(ParameterError, match="hold"):
        solve_ocp(OcpProblem(TABLE1_PATH, SETTLE_BY, TABLE1_START, TABLE1_MODEL, 15.0, 60), runs=[], hold=1.5)


def test_held_course_start_flies_straight_then_the_law_onto_the_path():
    from acvf_design.analysis.ocp.warm_starts import held_guess, hold_intervals, straight_guess

    start = (0.0, 30.0, math.pi)  # h = 20/750 s: the held course is not a whole number of the run's steps
    (run,) = law_runs(TABLE1_PATH, start, TABLE1_MODEL, 20.0, ["proposed"], dt=LAW_DT)
    problem = OcpProblem(TABLE1_PATH, 10.0, start, TABLE1_MODEL, 20.0, 750)
    tr = Transcription(problem.spec, TABLE1_MODEL, 20.0, 750)
    n = hold_intervals(tr, problem.settle_by)
    assert n == round(0.25 * 10.0 / tr.h) and hold_intervals(tr, 10.0, None) == 0 == hold_intervals(tr, 10.0, 0.0)
    states, _ = tr.unpack(held_guess(tr, problem, run, n))
    straight, _ = tr.unpack(straight_guess(tr, start))
    np.testing.assert_allclose(states[:, : n + 1], straight[:, : n + 1], atol=1e-9)  # the held course: straight flight
    e, _ = tr.path_values(states)
    assert abs(e[n]) > 10.0 and np.all(np.abs(e[-100:]) < 0.2)  # then the law, from there, onto the path
    assert np.abs(states[:, n + 1 :] - straight[:, n + 1 :]).max() > 50.0


def test_result_does_not_depend_on_the_order_starts_finish_in(nonconvex_runs, monkeypatch):
    from acvf_design.analysis.ocp import multistart

    sequential = _nonconvex("facing-away", nonconvex_runs, jobs=1)
    assert sequential.starts_run < sequential.starts_planned  # it stopped early: the order could matter
    pool = _ScrambledPool(3)
    monkeypatch.setattr(multistart, "worker_pool", lambda processes: pool)
    scrambled = _nonconvex("facing-away", nonconvex_runs, jobs=3)
    assert pool.answered != sorted(pool.answered)  # the starts did finish out of order
    assert [(s.label, s.objective) for s in scrambled.starts] == [(s.label, s.objective) for s in sequential.starts]
    assert (scrambled.effort_best_found, scrambled.best_start) == (sequential.effort_best_found, sequential.best_start)


def test_worker_pool_reports_a_dead_worker_and_carries_on():
    pool = WorkerPool(1)
    try:
        pool.call(os._exit, 3)
        ((_, ok, why),) = pool.results()
        assert not ok and "died" in why and "3" in why
        task = pool.call(math.hypot, 3.0, 4.0)
        assert pool.results() == [(task, True, 5.0)]
        task = pool.call(math.sqrt, -1.0)
        ((got, ok, why),) = pool.results()
        assert got == task and not ok and why.startswith("ValueError")
        # A task nobody needs any more is stopped, not waited for: the worker is free long before 60 s.
        pool.call(time.sleep, 60.0)
        t0 = time.perf_counter()
        pool.forget()
        assert pool.results() == [] and pool.idle() == 1
        assert time.perf_counter() - t0 < 30.0
    finally:
        pool.close()
    with pytest.raises(ParameterError, match="jobs"):
        resolve_jobs(-1)
    assert resolve_jobs(0) >= 1 and resolve_jobs(3) == 3


def test_cli_ocp_all_starts_agrees_with_the_early_stop(capsys):
    base = ["ocp", "--settle-by", "4.25", "--laws", "proposed,nelson,lqr,arcsine", "--intervals", "60", "--no-refine", "--dt", "0.005"]
    assert main([*base, "--jobs", "2", "--json"]) == 0
    stopped = _strict_json(capsys.readouterr().out)
    assert main([*base, "--jobs", "1", "--all-starts", "--json"]) == 0
    full = _strict_json(capsys.readouterr().out)
    assert full["starts_run"] == full["starts_planned"] == 12 and len(full["starts"]) == 12  # 4 laws, held and perturbed
    assert stopped["jobs"] == 2 and stopped["starts_planned"] == 12 and stopped["starts_run"] == len(stopped["starts"]) <= 12
    assert stopped["effort_best_found"] == pytest.approx(full["effort_best_found"], rel=1e-6)
    assert main([*base, "--jobs", "-1", "--json"]) == 2
    assert "jobs" in capsys.readouterr().err


def test_multistart_benchmark_reports_wall_time_in_single_solves():
    b = multistart_benchmark(intervals=60, jobs=2, repeats=1, dt=0.01, laws=["proposed", "nelson", "lqr"])
    variants = {"sequential_all_starts", "sequential_stopped", "parallel_stopped_cold", "parallel_stopped", "parallel_stopped_warm"}
    assert set(b["variants"]) == variants
    assert b["one_solve_s"] > 0 and b["same_best"]
    full = b["variants"]["sequential_all_starts"]
    for v in b["variants"].values():
        assert v["ratio_to_one_solve"] == pytest.approx(v["wall_s"] / b["one_solve_s"])
        assert v["starts_run"] <= v["starts_planned"] == full["starts_planned"] == full["starts_run"]
        assert v["meets_goal"] == (v["ratio_to_one_solve"] <= b["goal_ratio"])
        assert v["multistart_wall_s"] <= v["wall_s"]
    json.dumps(b, allow_nan=False)
