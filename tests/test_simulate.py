"""The simulator: converged fixed-step RK4, agreement with the adaptive reference, batches, limits, bad input."""

import json
import math

import numpy as np
import pytest

from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model, course_rate, ground_speed, heading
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
    # The look-ahead laws cost 3-5x more per step; 10 s still covers NPFG's settling (9.25 s).
    duration = 10.0 if law in LOOK_AHEAD_LAWS else 15.0
    coarse = simulate(derivations[law], start=START, model=MODEL, duration=duration, dt=1e-3).metrics
    fine = simulate(derivations[law], start=START, model=MODEL, duration=duration, dt=5e-4).metrics
    assert coarse.settled == fine.settled
    if coarse.settled:
        assert abs(coarse.settling_time_s - fine.settling_time_s) < 1e-3
    assert abs(coarse.control_effort - fine.control_effort) < 1e-3 * fine.control_effort
    assert abs(coarse.final_error_m - fine.final_error_m) < 1e-4


@pytest.mark.parametrize("law", ["proposed", "nelson", "gvf", "lqr", "npfg"])
def test_fixed_step_agrees_with_the_adaptive_reference(law, derivations):
    fixed = simulate(derivations[law], start=START, model=MODEL, duration=15.0)
    ref = simulate_reference(derivations[law], start=START, model=MODEL, duration=15.0, rtol=1e-10, atol=1e-10)
    assert ref.metrics.settled and fixed.metrics.settled
    assert abs(fixed.metrics.settling_time_s - ref.metrics.settling_time_s) < 1e-5
    assert fixed.metrics.control_effort == pytest.approx(ref.metrics.control_effort, rel=1e-6)
    for key in ("x", "y", "chi"):
        assert np.max(np.abs(fixed.history[key] - ref.history[key])) < 1e-5


def test_table1_proposed_row_reproduces_on_both_integrators(derivations):
    for result in (
        simulate(derivations["proposed"], start=START, model=MODEL),
        simulate_reference(derivations["proposed"], start=START, model=MODEL),
    ):
        assert abs(result.metrics.settling_time_s - 4.24) <= 0.01
        assert abs(result.metrics.control_effort - 342.5) <= 0.01 * 342.5
    # Pinned: what this toolkit computes (the paper prints 4.24 s and 342.5).
    assert result.metrics.settling_time_s == pytest.approx(4.247869, abs=2e-6)
    assert result.metrics.control_effort == pytest.approx(342.7489, abs=1e-3)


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


def test_result_serialises_without_nan_and_plots_four_panels(derivations):
    result = simulate(derivations["l1"], start=START, model=MODEL, duration=3.0)
    assert not result.metrics.settled
    payload = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert payload["settling_time_s"] is None and payload["settled"] is False
    fig = result.plot()
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[:4] == ["(a) trajectory", "(b) course angle", "(c) tracking error", "(d) lateral acceleration"]
    assert [child.get_title() for child in fig.axes[2].child_axes] == ["zoom"]
    assert len(fig.axes[0].lines) >= 3  # trajectory, start marker, path
    import matplotlib.pyplot as plt

    plt.close(fig)
