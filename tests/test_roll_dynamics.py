"""Roll dynamics (lag, rate limit, Padé delay) flown alike by every backend, checked against a re-implementation.

The re-implementation below types the vehicle model again from its definition (wind triangle, coordinated
turn, first-order roll lag with a rate limit behind a first-order Padé delay) and integrates it with its own
RK4; only the guidance law is the generated program (tested against the symbolic form elsewhere).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError
from acvf_design.sim.closed_loop import RollForm
from acvf_design.sim.loop import ClosedLoop, resolve
from acvf_design.sim.model import Model
from acvf_design.sim.reference import simulate_reference
from acvf_design.sim.results import band_note
from acvf_design.sim.simulate import simulate, simulate_batch

PATH = "10*sin(0.05*x)"
START = (-100.0, -20.0, math.pi / 2)
G = 9.80665


def _independent_effort(law: str, model: Model, start: tuple[float, float, float], duration: float, dt: float) -> float:
    """∫ a_u² dt of the lagged closed loop, typed again from the model's definition (own RK4, own equations)."""
    derivation = resolve(PATH, law)
    guidance = load_program(derivation.program, backend="math")
    params = ClosedLoop(derivation, model, {}).params
    wx, wy, va = model.wind_speed * math.cos(model.wind_direction), model.wind_speed * math.sin(model.wind_direction), model.airspeed
    limit, tau, rate, delay = model.bank_limit, model.roll_tau, model.roll_rate_limit, model.roll_delay

    def clip(v: float, lim: float | None) -> float:
        return v if lim is None else max(-lim, min(lim, v))

    def rates(s: list[float]) -> list[float]:
        x, y, chi, _, phi, d = s
        c, sn = math.cos(chi), math.sin(chi)
        cross = wx * sn - wy * c
        v_g = wx * c + wy * sn + math.sqrt(va * va - cross * cross)
        cos_crab = math.sqrt(va * va - cross * cross) / va
        out = guidance(x, y, chi, v_g, **params)
        wanted = out["a_cmd"] * cos_crab / v_g if "a_cmd" in out else params["alpha"] * (out["chi_c"] - chi)
        target = clip(math.atan(v_g * wanted / (G * cos_crab)), limit)
        if delay > 0:
            d_dot, delayed = 2.0 * (target - d) / delay, clip(2.0 * d - target, limit)
        else:
            d_dot, delayed = 0.0, target
        phi_dot = clip((delayed - phi) / tau, rate)
        chi_dot = G / v_g * math.tan(phi) * cos_crab
        return [v_g * c, v_g * sn, chi_dot, (v_g * chi_dot) ** 2, phi_dot, d_dot]

    s = [*start, 0.0, 0.0, 0.0]
    for _ in range(int(round(duration / dt))):
        k1 = rates(s)
        k2 = rates([a + 0.5 * dt * b for a, b in zip(s, k1, strict=True)])
        k3 = rates([a + 0.5 * dt * b for a, b in zip(s, k2, strict=True)])
        k4 = rates([a + dt * b for a, b in zip(s, k3, strict=True)])
        s = [a + dt / 6.0 * (p + 2.0 * q + 2.0 * r + w) for a, p, q, r, w in zip(s, k1, k2, k3, k4, strict=True)]
    return s[3]


LAGGED = [
    Model(airspeed=10.0, wind_speed=3.0, roll_tau=0.5, bank_limit=math.radians(45.0)),
    Model(
        airspeed=12.0,
        wind_speed=4.0,
        wind_direction=1.2,
        roll_tau=0.35,
        roll_rate_limit=math.radians(60.0),
        roll_delay=0.12,
        bank_limit=math.radians(30.0),
    ),
]


@pytest.mark.parametrize("law", ["proposed", "npfg"])
@pytest.mark.parametrize("model", LAGGED, ids=["lag", "lag+rate+delay"])
def test_the_compiled_kernel_flies_the_model_as_an_independent_re_implementation_does(law, model):
    run = simulate(PATH, law, START, model, duration=6.0, dt=0.01, record_dt=6.0)
    assert run.engine == "compiled"
    expected = _independent_effort(law, model, START, 6.0, 0.01)
    assert run.metrics.control_effort == pytest.approx(expected, rel=1e-9)


def test_the_numba_kernel_flies_the_same_lagged_model():
    pytest.importorskip("numba")
    from acvf_design.sim.batch import kernel_values, model_kernel
    from acvf_design.sim.numba_engine import NumbaBatchKernel

    model = LAGGED[1]
    derivation = resolve(PATH, "proposed")
    values = kernel_values(ClosedLoop(derivation, model, {}))
    starts = np.array([START, (-60.0, 30.0, 0.4)])
    c = model_kernel(derivation, model).run(starts, values, 500, 0.01)
    n = NumbaBatchKernel(derivation, bank_limited=True, roll=RollForm.of(model)).run(starts, values, 500, 0.01)
    for name in ("J", "bank", "bank_delay", "peak_bank", "x", "chi"):
        assert np.allclose(c[name], n[name], rtol=1e-12, atol=1e-12), name


def test_the_adaptive_reference_converges_to_the_lagged_rk4_run():
    model = Model(airspeed=10.0, wind_speed=2.0, roll_tau=0.4)
    ref = simulate_reference(PATH, "proposed", START, model, duration=4.0, sample_dt=0.01)
    run = simulate(PATH, "proposed", START, model, duration=4.0, dt=0.005)
    assert run.metrics.control_effort == pytest.approx(ref.metrics.control_effort, rel=1e-6)
    assert np.allclose(run.history["phi"][::2], ref.history["phi"], atol=1e-6)


def test_the_bank_of_a_lagged_run_starts_level_and_respects_the_rate_limit():
    model = LAGGED[1]
    run = simulate(PATH, "proposed", START, model, duration=4.0, dt=0.01)
    phi = run.history["phi"]
    assert phi[0] == 0.0
    assert np.max(np.abs(np.diff(phi))) / 0.01 <= model.roll_rate_limit * (1 + 1e-9)
    assert np.max(np.abs(phi)) <= model.bank_limit + 1e-12


def test_a_lag_slows_the_table1_run_that_settles_without_one():
    fast = Model(airspeed=10.0, wind_speed=3.0, bank_limit=math.radians(45.0))
    lagged = dataclasses.replace(fast, roll_tau=0.5)
    free = simulate(PATH, "proposed", START, fast, duration=30.0, dt=0.01, record_dt=1.0)
    slow = simulate(PATH, "proposed", START, lagged, duration=30.0, dt=0.01, record_dt=1.0)
    assert free.metrics.settled and not slow.metrics.settled
    assert slow.metrics.control_effort > free.metrics.control_effort


def test_the_band_is_a_parameter_and_a_run_that_never_enters_it_says_so():
    lagged = Model(airspeed=10.0, wind_speed=3.0, roll_tau=0.5, bank_limit=math.radians(45.0))
    tight = simulate(PATH, "proposed", START, lagged, duration=30.0, dt=0.01)
    loose = simulate(PATH, "proposed", START, lagged, duration=30.0, dt=0.01, band=2.0)
    assert loose.metrics.settled and loose.band == 2.0 and loose.to_dict()["band_m"] == 2.0
    assert not tight.metrics.settled
    assert "(|e| <= 2 m)" in repr(loose)
    far = simulate(PATH, "proposed", START, lagged, duration=2.0, dt=0.01)
    assert band_note(far.history, far.band).startswith("never entered the ±0.2 m band")
    batch = simulate_batch(PATH, "proposed", [START], lagged, duration=30.0, dt=0.01, band=2.0)
    assert batch.metrics[0].settling_time_s == pytest.approx(loose.metrics.settling_time_s, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"roll_rate_limit": 1.0}, "needs a roll time constant"),
        ({"roll_tau": 0.3, "roll_rate_limit": -1.0}, "roll rate limit must be positive"),
        ({"roll_tau": 0.3, "roll_delay": float("nan")}, "roll delay must be non-negative"),
    ],
)
def test_bad_roll_dynamics_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ParameterError, match=message) as err:
        Model(**kwargs)
    assert "\n" not in str(err.value)


def test_a_non_positive_band_is_refused():
    with pytest.raises(ParameterError, match="settling band must be a positive"):
        simulate(PATH, "proposed", START, duration=1.0, band=0.0)
