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
from acvf_design.sim.model import Model, heading_course, start_headings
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


# ------------------------------------------------------------------------------------------
# the whole wind envelope: the heading form
# ------------------------------------------------------------------------------------------


def test_the_heading_form_is_the_course_form_where_both_are_defined():
    """Below the airspeed both forms fly the same vehicle: the heading form's run matches the course form's."""
    model = Model(airspeed=10.0, wind_speed=6.0, wind_direction=0.7, bank_limit=math.radians(35.0), roll_tau=0.3)
    derivation = resolve(PATH, "proposed")
    start = np.array([[-100.0, -20.0, math.pi / 2], [-60.0, 25.0, 0.3]])
    runs = {}
    for heading in (False, True):
        loop = ClosedLoop(derivation, model, {})
        loop.heading = heading
        angle = start_headings(start[:, 2], loop.airspeed, loop.wind_x, loop.wind_y)[0] if heading else start[:, 2]
        state = (start[:, 0].copy(), start[:, 1].copy(), angle, np.zeros(2))
        for _ in range(400):
            state, terms = loop.step(state, 0.01)
        course = heading_course(state[2], loop.airspeed, loop.wind_x, loop.wind_y)[0] if heading else state[2]
        runs[heading] = (state[0], state[1], state[3], course)
    for a, b in zip(runs[False], runs[True], strict=True):
        assert np.allclose(a, b, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("ratio", [1.0, 1.2, 1.5])
@pytest.mark.parametrize("law", ["proposed", "npfg", "l1"])
def test_winds_up_to_one_and_a_half_airspeeds_fly_alike_on_every_engine(ratio, law):
    model = Model(airspeed=10.0, wind_speed=10.0 * ratio, wind_direction=math.radians(30.0), bank_limit=math.radians(35.0))
    assert model.heading_form
    scalar = simulate(PATH, law, (-100.0, -20.0, 0.0), model, duration=8.0, dt=0.01, engine="scalar")
    compiled = simulate(PATH, law, (-100.0, -20.0, 0.0), model, duration=8.0, dt=0.01, record_dt=1.0)
    assert compiled.engine == "compiled"
    assert compiled.metrics.control_effort == pytest.approx(scalar.metrics.control_effort, rel=1e-12)
    assert np.allclose(compiled.history["chi"], scalar.history["chi"][::100], atol=1e-12)
    # the course is the ground track's: the state is the heading
    assert np.allclose(np.tan(scalar.history["chi"][1:]), np.diff(scalar.history["y"]) / np.diff(scalar.history["x"]), rtol=0.05, atol=0.05)
    batch = simulate_batch(PATH, law, [(-100.0, -20.0, 0.0), (-100.0, -20.0, math.pi + math.radians(30.0))], model, duration=8.0, dt=0.01)
    assert batch.metrics[0].control_effort == pytest.approx(scalar.metrics.control_effort, rel=1e-12)
    assert batch.metrics[1] is None and "cannot be flown in this wind" in batch.failures[1]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"wind_speed": 12.0}, "heading form, which needs a bank limit"),
        ({"wind_speed": 16.0, "bank_limit": 0.6}, "above 1.5 x the airspeed"),
        ({"wind_speed": 12.0, "bank_limit": 0.6, "a_max": 5.0}, "a_max is not flown in the heading form"),
    ],
)
def test_winds_beyond_the_envelope_or_without_a_bank_limit_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ParameterError, match=message) as err:
        Model(airspeed=10.0, **kwargs)
    assert "\n" not in str(err.value)


def test_a_start_course_the_wind_does_not_allow_is_refused_in_one_line():
    model = Model(airspeed=10.0, wind_speed=12.0, wind_direction=0.0, bank_limit=0.6)
    with pytest.raises(ParameterError, match="cannot be flown in a 12 m/s wind"):
        simulate(PATH, "proposed", (-100.0, -20.0, math.pi), model, duration=1.0)


def test_a_model_file_gives_the_command_line_its_roll_dynamics(tmp_path, capsys):
    import json

    from acvf_design.commands.cli import main

    model_file = tmp_path / "j3cub.json"
    model_file.write_text(json.dumps({"roll": {"time_constant_s": 0.4, "rate_limit_deg_s": 60.0, "delay_s": 0.05, "fit_rms_deg": 1.0}}))
    argv = ["simulate", "--model", str(model_file), "--bank-limit", "30", "--duration", "2", "--dt", "0.01", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["roll_tau_s"], out["roll_rate_limit_deg_s"], out["roll_delay_s"]) == (0.4, pytest.approx(60.0), 0.05)
    assert main([*argv[:-1], "--roll-tau", "0.3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "acvf: error: --model sets the roll dynamics: leave out --roll-tau, --roll-rate-limit and --roll-delay"


def test_the_adaptive_reference_flies_the_heading_form_too():
    model = Model(airspeed=10.0, wind_speed=13.0, wind_direction=math.radians(30.0), bank_limit=math.radians(35.0))
    ref = simulate_reference(PATH, "npfg", (-100.0, -20.0, 0.0), model, duration=4.0, sample_dt=0.01)
    run = simulate(PATH, "npfg", (-100.0, -20.0, 0.0), model, duration=4.0, dt=0.005)
    assert run.metrics.control_effort == pytest.approx(ref.metrics.control_effort, rel=1e-5)
    assert np.allclose(run.history["chi"][::2], ref.history["chi"], atol=1e-5)


def test_a_model_file_gives_every_sweep_case_its_roll_dynamics(tmp_path):
    import json

    from acvf_design.commands.cli import main
    from acvf_design.sweep import SweepStore, load_config, plan

    model_file = tmp_path / "fit.json"
    model_file.write_text(json.dumps({"roll": {"time_constant_s": 0.3, "rate_limit_deg_s": None, "delay_s": 0.1}}))
    config = tmp_path / "sweep.toml"
    config.write_text('[sweep]\ncompute = ["metrics"]\n[parameters]\nk = [0.12, 0.24]\n[simulation]\nduration = 3.0\ndt = 0.005\n')
    store = tmp_path / "s.db"
    assert main(["sweep", str(config), "--store", str(store), "--model", str(model_file), "--json"]) == 0
    with SweepStore(store) as db:
        rows = db.rows()
    assert len(rows) == 2 and all(r["spec"]["model"] == {"roll_tau_s": 0.3, "roll_delay_s": 0.1} for r in rows)
    assert {r["key"] for r in rows}.isdisjoint(c.key for c in plan(load_config(config)))  # other cases than the config's own
