"""The bank-limited vehicle model against closed forms written here, and the same model in every backend."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acvf_design.errors import ParameterError
from acvf_design.sim.model import Model, course_rate
from acvf_design.sim.simulate import simulate, simulate_batch

G = 9.80665
PATH = "10*sin(0.05*x)"
# Below the path heading away from it (course -90 deg): a law must turn through about 170 deg.
AWAY = (0.0, -40.0, -math.pi / 2)
# The sign law with a large gain commands |chi_dot_c| ~ 50 rad/s: far beyond any bank limit until chi_tilde = 0.
SATURATING = {"eta": 50.0}
LIMIT = math.radians(30.0)


def _saturated_turn(model: Model, duration: float = 1.5):
    return simulate(PATH, "proposed-sign", AWAY, model, SATURATING, duration=duration)


def _independent_turn(model: Model, times: np.ndarray, sense: float) -> np.ndarray:
    """x, y, chi of a steady coordinated turn at the bank limit, from the wind triangle alone (solve_ivp)."""
    from scipy.integrate import solve_ivp

    v_a = model.airspeed
    w_x, w_y = model.wind_speed * math.cos(model.wind_direction), model.wind_speed * math.sin(model.wind_direction)

    def rates(_t: float, s: np.ndarray) -> list[float]:
        chi = s[2]
        # heading psi with v_a (cos psi, sin psi) + w along (cos chi, sin chi): v_a sin(psi - chi) = w_x sin chi - w_y cos chi
        sin_crab = (w_x * math.sin(chi) - w_y * math.cos(chi)) / v_a
        cos_crab = math.sqrt(1.0 - sin_crab**2)
        v_g = v_a * cos_crab + w_x * math.cos(chi) + w_y * math.sin(chi)
        return [v_g * math.cos(chi), v_g * math.sin(chi), sense * G / v_g * math.tan(model.bank_limit) * cos_crab]

    sol = solve_ivp(rates, (0.0, times[-1]), list(AWAY), t_eval=times, rtol=1e-11, atol=1e-11, method="DOP853")
    return sol.y


def test_saturated_turn_matches_the_coordinated_turn_in_wind():
    model = Model(10.0, 5.0, math.radians(30.0), bank_limit=LIMIT)
    run = _saturated_turn(model)
    h = run.history
    assert run.metrics.bank_saturation_fraction == 1.0  # the limit holds at every sample: a steady max-bank turn
    sense = float(np.sign(h["chi"][1] - h["chi"][0]))
    assert sense != 0 and np.all(sense * np.diff(h["chi"]) > 0)  # one steady turn (about 170 deg to go: either way)
    x, y, chi = _independent_turn(model, h["t"], sense)
    np.testing.assert_allclose(h["x"], x, atol=1e-7)
    np.testing.assert_allclose(h["y"], y, atol=1e-7)
    np.testing.assert_allclose(h["chi"], chi, atol=1e-9)
    np.testing.assert_allclose(np.abs(h["phi"]), LIMIT, rtol=1e-12)
    assert run.metrics.peak_bank_deg == pytest.approx(30.0, rel=1e-12)


def test_air_relative_turn_is_a_circle_of_the_bank_radius():
    model = Model(12.0, 6.0, math.radians(-50.0), bank_limit=math.radians(35.0))
    run = _saturated_turn(model, duration=2.0)
    h = run.history
    w_x, w_y = model.wind
    qx, qy = h["x"] - w_x * h["t"], h["y"] - w_y * h["t"]
    # algebraic least-squares circle: x² + y² = 2 a x + 2 b y + c
    design = np.column_stack([2 * qx, 2 * qy, np.ones_like(qx)])
    (a, b, c), *_ = np.linalg.lstsq(design, qx**2 + qy**2, rcond=None)
    radius = math.sqrt(c + a * a + b * b)
    expected = model.airspeed**2 / (G * math.tan(model.bank_limit))
    assert radius == pytest.approx(expected, rel=1e-6)
    np.testing.assert_allclose(np.hypot(qx - a, qy - b), expected, rtol=1e-6)


def test_roll_lag_follows_the_first_order_response():
    tau = 0.3
    model = Model(10.0, 5.0, math.radians(30.0), bank_limit=LIMIT, roll_tau=tau)
    run = _saturated_turn(model, duration=1.0)
    h = run.history
    # the target is the limit throughout, the bank starts wings level: phi = phi_max (1 - exp(-t / tau))
    sense = float(np.sign(h["phi"][1]))
    np.testing.assert_allclose(h["phi"], sense * LIMIT * -np.expm1(-h["t"] / tau), rtol=1e-9, atol=1e-12)
    assert run.metrics.bank_saturation_fraction == 1.0
    assert run.metrics.peak_bank_deg < 30.0


def test_a_limit_never_reached_changes_nothing():
    free = simulate(PATH, "proposed", model=Model(), duration=6.0)
    assert free.metrics.peak_bank_deg < 60.0
    limited = simulate(PATH, "proposed", model=Model(bank_limit=math.radians(89.0)), duration=6.0)
    for key in ("x", "y", "chi", "a_u", "phi", "effort"):
        np.testing.assert_array_equal(limited.history[key], free.history[key], err_msg=key)
    assert limited.metrics.bank_saturation_fraction == 0.0


def test_course_rate_clip_equals_the_clipped_bank():
    chi_c = np.linspace(-3, 3, 41)
    v_g, cos_crab = 12.0, 0.9
    rate = course_rate(0.0, chi_c, 1.0, v_g, bank_limit=LIMIT, cos_crab=cos_crab)
    phi = np.clip(np.arctan(v_g * chi_c / (G * cos_crab)), -LIMIT, LIMIT)
    np.testing.assert_allclose(rate, G / v_g * np.tan(phi) * cos_crab, rtol=1e-12)
    assert course_rate(0.0, 0.01, 1.0, v_g, bank_limit=LIMIT, cos_crab=cos_crab, xp=math) == 0.01
    with pytest.raises(ValueError, match="cos_crab"):
        course_rate(0.0, 1.0, 1.0, v_g, bank_limit=LIMIT)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_batch_backends_fly_the_same_limited_model(backend):
    model = Model(bank_limit=math.radians(25.0))
    starts = np.array([[-100.0, -20.0, math.pi / 2], [-60.0, 30.0, 0.4], AWAY])
    batch = simulate_batch(PATH, "proposed", starts, model, duration=4.0, backend=backend)
    for j, start in enumerate(starts):
        single = simulate(PATH, "proposed", tuple(start), model, duration=4.0)
        got = batch.metrics[j]
        assert got.control_effort == pytest.approx(single.metrics.control_effort, rel=1e-10)
        assert got.peak_accel == pytest.approx(single.metrics.peak_accel, rel=1e-10)
        assert got.final_error_m == pytest.approx(single.metrics.final_error_m, rel=1e-9, abs=1e-12)
        if backend == "compiled":
            assert got.peak_bank_deg == pytest.approx(single.metrics.peak_bank_deg, rel=1e-12)
            assert got.bank_saturation_fraction == pytest.approx(single.metrics.bank_saturation_fraction, abs=1e-12)
        assert single.metrics.peak_bank_deg <= 25.0 + 1e-9
    assert single.metrics.bank_saturation_fraction > 0.1  # the limit was active


@pytest.mark.parametrize("extra", [{}, {"roll_rate_limit": 0.8, "roll_delay": 0.15}])
def test_roll_dynamics_run_the_same_on_the_kernel_numpy_and_the_scalar_loop(extra):
    model = Model(bank_limit=LIMIT, roll_tau=0.4, **extra)
    starts = np.array([[-100.0, -20.0, math.pi / 2], [-60.0, 30.0, 0.4]])
    compiled = simulate_batch(PATH, "proposed", starts, model, duration=2.0, backend="compiled")
    batch = simulate_batch(PATH, "proposed", starts, model, duration=2.0, backend="numpy")
    for j, start in enumerate(starts):
        assert compiled.metrics[j].control_effort == pytest.approx(batch.metrics[j].control_effort, rel=1e-12)
        assert compiled.metrics[j].peak_bank_deg == pytest.approx(batch.metrics[j].peak_bank_deg, rel=1e-12)
        single = simulate(PATH, "proposed", tuple(start), model, duration=2.0)
        assert batch.metrics[j].control_effort == pytest.approx(single.metrics.control_effort, rel=1e-12)
        assert batch.final_state[j, 2] == pytest.approx(single.history["chi"][-1], rel=1e-12)


@pytest.mark.slow
def test_ocp_respects_the_same_bound():
    from acvf_design.analysis.ocp.multistart import solve_ocp
    from acvf_design.analysis.ocp.problem import OcpProblem

    free = solve_ocp(OcpProblem(PATH, settle_by=10.0, model=Model(), intervals=300), laws=("proposed",), perturbations=0, refine=False)
    limit = 35.0
    assert free.trajectory.metrics.peak_bank_deg > limit + 1.0  # the bound will be active
    bounded = solve_ocp(
        OcpProblem(PATH, settle_by=10.0, model=Model(bank_limit=math.radians(limit)), intervals=300),
        laws=("proposed",),
        perturbations=0,
        refine=False,
    )
    assert bounded.trajectory.metrics.peak_bank_deg <= limit + 1e-3
    assert bounded.effort_best_found > free.effort_best_found
    with pytest.raises(ParameterError, match="roll lag"):
        OcpProblem(PATH, settle_by=10.0, model=Model(roll_tau=0.5, a_max=5.0))
    with pytest.raises(ParameterError, match="course form .* undefined for a wind at or above the airspeed"):
        OcpProblem(PATH, settle_by=10.0, model=Model(wind_speed=12.0, bank_limit=math.radians(35.0)))
