"""The simulator: converged fixed-step RK4, agreement with the adaptive reference, batches, limits, bad input."""

import json
import math
import pickle
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws.derive import derive
from acvf_design.paths import parse_path
from acvf_design.sim.integrators import rk4_step
from acvf_design.sim.model import Model, course_rate, ground_speed, heading
from acvf_design.sim.results import BatchResult, SimResult
from acvf_design.sim.simulate import ClosedLoop, simulate, simulate_batch, simulate_reference

SINE = "10*sin(0.05*x)"
START = (-100.0, -20.0, math.pi / 2)
MODEL = Model.from_degrees(10.0, 5.0, 30.0)

#: Every law with a continuous command (the sign law chatters: its numbers depend on the step by design).
SMOOTH_LAWS = ["proposed", "nelson", "arcsine", "l1", "npfg", "gvf", "lqr", "carrot"]
LOOK_AHEAD_LAWS = ("l1", "npfg", "carrot")


@pytest.fixture(scope="module")
def derivations():
    return {law: derive(SINE, law) for law in SMOOTH_LAWS}


@pytest.mark.parametrize("law", SMOOTH_LAWS)
def test_halving_the_step_changes_settling_by_under_1ms_and_effort_by_under_0p1_percent(law, derivations):
    # The look-ahead laws cost 3-5x more per step; 10 s still covers NPFG's settling (9.25 s). Flown on the compiled
    # kernel (the same closed loop as the scalar run, to ~1e-12: tests/test_kernels.py), both steps in one call each.
    duration = 10.0 if law in LOOK_AHEAD_LAWS else 15.0

    def run(dt: float):
        return simulate_batch(derivations[law], starts=[START], model=MODEL, duration=duration, dt=dt, backend="compiled").metrics[0]

    coarse, fine = run(1e-3), run(5e-4)
    assert coarse.settled == fine.settled
    if coarse.settled:
        assert abs(coarse.settling_time_s - fine.settling_time_s) < 1e-3
    assert abs(coarse.control_effort - fine.control_effort) < 1e-3 * fine.control_effort
    assert abs(coarse.final_error_m - fine.final_error_m) < 1e-4


@pytest.mark.parametrize("law", ["proposed", "nelson", "gvf", "lqr", "npfg"])
def test_fixed_step_agrees_with_the_adaptive_reference(law, derivations):
    # 10 s: every one of these laws has settled by then (NPFG, the slowest, at 9.25 s), so the runs are compared
    # through the approach, the settling and the tracking after it (Table I's 15 s matter for its effort only).
    fixed = simulate(derivations[law], start=START, model=MODEL, duration=10.0)
    ref = simulate_reference(derivations[law], start=START, model=MODEL, duration=10.0, rtol=1e-10, atol=1e-10)
    assert ref.metrics.settled and fixed.metrics.settled
    assert abs(fixed.metrics.settling_time_s - ref.metrics.settling_time_s) < 1e-5
    assert fixed.metrics.control_effort == pytest.approx(ref.metrics.control_effort, rel=1e-6)
    for key in ("x", "y", "chi"):
        assert np.max(np.abs(fixed.history[key] - ref.history[key])) < 1e-5


def independent_table1_run(law: str, duration: float = 15.0) -> tuple[float, float, np.ndarray]:
    """Settling time, effort and final (x, y, chi) of Table I, written here apart from the simulator.

    The model is typed out from the paper (wind triangle (2), course model (3) with alpha, path
    y = 10 sin(0.05 x), e = f(x) - y); only the law's command comes from its own generated code. The
    closed loop is integrated by DOP853 at rtol = atol = 1e-11 and the band crossing is found on the
    dense output.
    """
    program = derive(SINE, law).program
    command = load_program(program, backend="math")
    params = program.defaults()
    alpha, v_a = params["alpha"], MODEL.airspeed
    w_x, w_y = 5.0 * math.cos(math.radians(30.0)), 5.0 * math.sin(math.radians(30.0))

    def rhs(t, s):
        x, y, chi, _ = s
        c, n = math.cos(chi), math.sin(chi)
        v_g = w_x * c + w_y * n + math.sqrt(v_a**2 - (w_x * n - w_y * c) ** 2)
        chi_dot = alpha * (command(x, y, chi, v_g, **params)["chi_c"] - chi)
        return [v_g * c, v_g * n, chi_dot, (v_g * chi_dot) ** 2]

    sol = solve_ivp(rhs, (0.0, duration), [*START, 0.0], method="DOP853", rtol=1e-11, atol=1e-11, dense_output=True)
    assert sol.success

    def outside(t):
        x, y = sol.sol(t)[:2]
        return abs(10.0 * math.sin(0.05 * x) - y) - 0.2

    grid = np.linspace(0.0, duration, int(round(duration * 1000)) + 1)
    last_out = max(i for i, t in enumerate(grid) if outside(t) > 0)
    settle = brentq(outside, grid[last_out], grid[last_out + 1], xtol=1e-13)
    return settle, float(sol.y[3, -1]), sol.y[:3, -1]


def test_table1_proposed_row_agrees_with_an_independent_integration(derivations):
    settle, effort, final = independent_table1_run("proposed")
    # The paper prints 4.24 s and 342.5 m²/s³.
    assert abs(settle - 4.24) <= 0.01 and abs(effort - 342.5) <= 0.01 * 342.5
    for result in (
        simulate(derivations["proposed"], start=START, model=MODEL),
        simulate_reference(derivations["proposed"], start=START, model=MODEL),
    ):
        assert result.metrics.settled
        assert abs(result.metrics.settling_time_s - settle) < 1e-5
        assert result.metrics.control_effort == pytest.approx(effort, rel=1e-6)
        assert np.max(np.abs([result.history[k][-1] for k in ("x", "y", "chi")] - final)) < 1e-5


def test_straight_line_without_wind_is_flown_exactly():
    # On y = 0, on the path and along it, with no wind: x = v_a t, y = chi = 0, no effort, settled at once.
    result = simulate("0*x", "proposed", (-5.0, 0.0, 0.0), Model(10.0, 0.0, 0.0), duration=2.0)
    h = result.history
    assert np.max(np.abs(h["x"] - (-5.0 + 10.0 * h["t"]))) < 1e-9
    assert np.all(h["y"] == 0.0) and np.all(h["chi"] == 0.0) and np.all(h["a_u"] == 0.0)
    m = result.metrics
    assert m.settled and m.settling_time_s == 0.0 and m.control_effort == 0.0 and m.peak_accel == 0.0


def test_every_step_is_the_shared_rk4_step(derivations):
    loop = ClosedLoop(derivations["proposed"], MODEL, {}, scalar=True)
    state = (*START, 0.0)
    for _ in range(3):
        state, _, _ = rk4_step(lambda s: loop.rhs(s[0], s[1], s[2]), state, 1e-3)
    run = simulate(derivations["proposed"], start=START, model=MODEL, duration=3e-3, dt=1e-3, engine="scalar")
    assert tuple(run.history[k][-1] for k in ("x", "y", "chi", "effort")) == state  # bit for bit
    batch = simulate_batch(derivations["proposed"], starts=[START, START], model=MODEL, duration=3e-3, dt=1e-3, backend="numpy")
    assert np.array_equal(batch.final_state, np.array([state[:3], state[:3]]))


def test_batch_equals_single_runs_with_per_case_gains_and_winds(derivations):
    starts = np.array([[-100.0, -20.0, math.pi / 2], [-80.0, 15.0, 0.0], [-60.0, -5.0, -0.5]])
    eta = np.array([1.0, 0.5, 2.0])
    wind_x = np.array([4.0, 0.0, -2.0])
    wind_y = np.array([2.0, 3.0, 1.0])
    batch = simulate_batch(derivations["proposed"], starts=starts, model=MODEL, params={"eta": eta}, duration=6.0, wind=(wind_x, wind_y))
    for j in range(3):
        speed = math.hypot(wind_x[j], wind_y[j])
        model = Model(10.0, speed, math.atan2(wind_y[j], wind_x[j]))
        single = simulate(derivations["proposed"], start=tuple(starts[j]), model=model, params={"eta": float(eta[j])}, duration=6.0).metrics
        got = batch.metrics[j]
        assert got.settled == single.settled
        assert got.control_effort == pytest.approx(single.control_effort, rel=1e-9)
        assert got.peak_accel == pytest.approx(single.peak_accel, rel=1e-9)
        if single.settled:
            assert got.settling_time_s == pytest.approx(single.settling_time_s, abs=1e-9)


def test_a_case_leaving_the_path_domain_is_a_failure_not_a_nan():
    path = "sqrt(60 - x)"
    batch = simulate_batch(path, "proposed", starts=[[50.0, 0.0, 0.0], [-100.0, 5.0, 0.0]], model=MODEL, duration=3.0)
    assert batch.metrics[0] is None and "undefined" in batch.failures[0]
    assert batch.metrics[1] is not None and batch.failures[1] is None
    with pytest.raises(PathDomainError, match="undefined"):
        simulate(path, "proposed", (50.0, 0.0, 0.0), MODEL, duration=3.0)
    with pytest.raises(PathDomainError, match="undefined|stalled"):
        simulate_reference(path, "proposed", (50.0, 0.0, 0.0), MODEL, duration=3.0)


def test_a_start_where_the_path_is_undefined_is_an_error():
    with pytest.raises(PathDomainError, match="x = -100"):
        simulate("log(x)", "proposed", START, MODEL, duration=1.0)
    with pytest.raises(PathDomainError):
        simulate_batch("log(x)", "proposed", starts=[START], model=MODEL, duration=1.0)


def test_course_rate_limit_in_every_namespace():
    import casadi

    rate = course_rate(0.0, 2.0, 1.0, 10.0, a_max=5.0)
    assert rate == pytest.approx(0.5)
    assert course_rate(0.0, -2.0, 1.0, 10.0, a_max=5.0, xp=math) == pytest.approx(-0.5)
    assert course_rate(0.0, 0.01, 1.0, 10.0, a_max=5.0) == pytest.approx(0.01)
    assert course_rate(0.0, 2.0, 1.0, 10.0) == pytest.approx(2.0)
    u = casadi.SX.sym("u")
    limited = casadi.Function("f", [u], [course_rate(0.0, u, 1.0, 10.0, a_max=5.0, xp=casadi)])
    assert float(limited(2.0)) == pytest.approx(0.5) and float(limited(-3.0)) == pytest.approx(-0.5)
    assert np.allclose(course_rate(np.zeros(3), np.array([-1.0, 0.1, 1.0]), 2.0, np.array([10.0, 10.0, 5.0]), a_max=4.0), [-0.4, 0.2, 0.8])


def test_lateral_acceleration_limit_in_closed_loop(derivations):
    free = simulate(derivations["proposed"], start=START, model=MODEL, duration=15.0)
    limited = simulate(derivations["proposed"], start=START, model=Model.from_degrees(10.0, 5.0, 30.0, a_max=6.0), duration=15.0)
    assert free.metrics.peak_accel > 10.0
    assert limited.metrics.peak_accel <= 6.0 + 1e-9
    assert np.max(np.abs(limited.history["a_u"])) <= 6.0 + 1e-9
    assert limited.metrics.settled and limited.metrics.settling_time_s > free.metrics.settling_time_s


def test_wind_triangle():
    chi = np.linspace(-math.pi, math.pi, 13)
    wx, wy = MODEL.wind
    v_g = ground_speed(chi, 10.0, wx, wy)
    assert np.all(v_g > 0)
    air = np.stack([v_g * np.cos(chi) - wx, v_g * np.sin(chi) - wy])
    assert np.allclose(np.hypot(*air), 10.0)
    psi = heading(chi, v_g, 10.0, wx, wy)
    assert np.allclose(10.0 * np.cos(psi) + wx, v_g * np.cos(chi))
    assert np.allclose(10.0 * np.sin(psi) + wy, v_g * np.sin(chi))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"airspeed": 10.0, "wind_speed": 10.0}, "at or above the airspeed"),
        ({"airspeed": 10.0, "wind_speed": 12.0}, "at or above the airspeed"),
        ({"airspeed": 0.0, "wind_speed": 0.0}, "airspeed must be positive"),
        ({"airspeed": 10.0, "wind_speed": -1.0}, "non-negative"),
        ({"airspeed": 10.0, "wind_speed": 1.0, "a_max": 0.0}, "a_max must be positive"),
    ],
)
def test_model_rejects_bad_input(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Model(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"duration": 0.0}, "duration must be positive"),
        ({"duration": -1.0}, "duration must be positive"),
        ({"dt": 0.0}, "step must be positive"),
        ({"dt": -1e-3}, "step must be positive"),
        ({"duration": 1.0, "dt": 0.3}, "whole number of steps"),
        ({"params": {"eta": 0.0}}, "eta must be positive"),
        ({"params": {"k": -0.1}}, "k must be positive"),
        ({"params": {"kappa": 1.0}}, "no parameter"),
    ],
)
def test_bad_timing_and_gains(kwargs, match, derivations):
    options = {"duration": 1.0, **kwargs}
    with pytest.raises(ParameterError, match=match):
        simulate(derivations["proposed"], start=START, model=MODEL, **options)
    with pytest.raises(ParameterError, match=match):
        simulate_batch(derivations["proposed"], starts=[START], model=MODEL, **options)


def test_wind_estimate_parameters_default_to_the_true_wind(derivations):
    loop = ClosedLoop(derivations["npfg"], MODEL, {}, scalar=True)
    assert loop.params["w_x"] == pytest.approx(MODEL.wind[0]) and loop.params["w_y"] == pytest.approx(MODEL.wind[1])
    given = ClosedLoop(derivations["npfg"], MODEL, {"w_x": 0.0}, scalar=True)
    assert given.params["w_x"] == 0.0 and given.params["w_y"] == pytest.approx(MODEL.wind[1])
    assert "w_x" not in ClosedLoop(derivations["proposed"], MODEL, {}, scalar=True).params


def test_a_start_course_in_degrees_warns():
    with pytest.warns(UserWarning, match="degrees were probably meant"):
        simulate(SINE, "proposed", (-100.0, -20.0, 90.0), MODEL, duration=0.01)
    with pytest.warns(UserWarning, match="degrees were probably meant"):
        simulate_batch(SINE, "proposed", [(-100.0, -20.0, 0.0), (-100.0, -20.0, -180.0)], MODEL, duration=0.01, backend="numpy")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(SINE, "proposed", (-100.0, -20.0, -2 * math.pi), MODEL, duration=0.01)


def test_default_horizon_is_the_paths(derivations):
    assert simulate(derivations["proposed"], start=START, model=MODEL, dt=0.01).metrics.duration_s == pytest.approx(15.0)
    circle = parse_path("implicit: x**2 + y**2 - 2500")
    assert circle.default_duration_s == 30.0
    assert simulate(circle, "proposed", (0.0, -70.0, 0.0), MODEL, dt=0.01).metrics.duration_s == pytest.approx(30.0)
    assert simulate_batch(circle, "proposed", [(0.0, -70.0, 0.0)], MODEL, dt=0.01).metrics[0].duration_s == pytest.approx(30.0)


def test_result_is_a_dataclass_with_a_short_repr_and_no_magic_attributes(derivations):
    result = simulate(derivations["proposed"], start=START, model=MODEL, duration=5.0)
    assert isinstance(result, SimResult)
    text = repr(result)
    assert len(text.splitlines()) <= 3 and len(text) < 400
    assert "proposed" in text and "settling time 4.248 s" in text and "effort" in text and "peak |a_u|" in text
    with pytest.raises(AttributeError):
        result.x  # noqa: B018 -- histories are result.history["x"]
    copy = pickle.loads(pickle.dumps(result))  # results travel back from worker processes
    assert copy.spec is None and copy.metrics == result.metrics and np.array_equal(copy.history["x"], result.history["x"])
    batch = simulate_batch(derivations["proposed"], starts=[START, (-80.0, 15.0, 0.0)], model=MODEL, duration=5.0)
    assert isinstance(batch, BatchResult) and "2 cases" in repr(batch) and len(repr(batch).splitlines()) == 1
    payload = json.loads(json.dumps(batch.to_dict(), allow_nan=False))
    assert payload["cases"] == 2 and payload["metrics"][0]["settling_time_s"] == pytest.approx(result.metrics.settling_time_s, abs=1e-9)


def test_plotting_leaves_the_backend_alone(derivations):
    import matplotlib
    import matplotlib.pyplot as plt

    before = matplotlib.get_backend()
    try:
        plt.switch_backend("svg")
        result = simulate(derivations["proposed"], start=START, model=MODEL, duration=1.0)
        fig = result.plot()
        batch = simulate_batch(derivations["proposed"], starts=[START], model=MODEL, duration=1.0, backend="numpy")
        ax = batch.plot()
        assert matplotlib.get_backend() == "svg"
        plt.close(fig)
        plt.close(ax.figure)
    finally:
        plt.switch_backend(before)


def test_result_serialises_without_nan_and_plots_four_panels(derivations):
    result = simulate(derivations["l1"], start=START, model=MODEL, duration=3.0)
    assert not result.metrics.settled
    payload = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert payload["settling_time_s"] is None and payload["settled"] is False
    assert len(json.loads(json.dumps(result.to_dict(include_history=True), allow_nan=False))["history"]["t"]) == 3001
    fig = result.plot()
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[:4] == ["(a) trajectory", "(b) course angle", "(c) tracking error", "(d) lateral acceleration"]
    assert [child.get_title() for child in fig.axes[2].child_axes] == ["zoom: e (m) against t (s)"]
    assert len(fig.axes[0].lines) >= 3  # trajectory, start marker, path
    lines = len(fig.axes[0].lines)
    assert result.plot(ax=fig.axes[:4], label="again") is fig and len(fig.axes[0].lines) > lines  # overlaid
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_a_law_has_one_colour_in_every_figure():
    """Each law is drawn in its registry colour, so figures of different studies can be read together."""
    from acvf_design.laws import law_names
    from acvf_design.sim.plotting import law_color, plot_runs

    spec = parse_path("10*sin(0.05*x)")
    runs = [simulate(spec, law, (-100.0, -20.0, math.radians(90.0)), duration=1.0) for law in ("nelson", "proposed")]
    fig = plot_runs(runs)
    colours = [line.get_color() for line in fig.axes[2].get_lines()[:2]]
    assert colours == [law_color("nelson"), law_color("proposed")] == [f"C{law_names().index('nelson')}", "C0"]
    assert law_color("no-such-law") is None
