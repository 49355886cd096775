"""V̇ sampling of a roll-lagged closed loop (``acvf_design.analysis.sampling``): the bank a fourth sampled coordinate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acvf_design.analysis.sampling import bank_range, lagged_sampling_program, sample_vdot, sample_vdot_numpy
from acvf_design.analysis.verify.evaluate import PathEvaluator
from acvf_design.codegen.compiler import CompilerUnavailable
from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import derive
from acvf_design.sim.closed_loop import AIRSPEED, WIND_X, WIND_Y
from acvf_design.sim.model import GRAVITY, Model, crab_cosine, ground_speed

PATH = "10*sin(0.05*x)"
MODEL = Model.from_degrees(10.0, 5.0, 30.0)
LAGGED = Model.from_degrees(10.0, 5.0, 30.0, roll_tau=0.5)
BOX = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi))


@pytest.fixture(scope="module")
def derivation():
    return derive(PATH, "proposed")


def _lagged(derivation, x, e, chi, phi):
    program = lagged_sampling_program(derivation)
    wx, wy = LAGGED.wind
    values = {**derivation.analysis.resolve({}), WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: LAGGED.airspeed}
    return load_program(program, "numpy")(x, e, chi, phi, **{n: values[n] for n in program.param_names})


def test_at_the_bank_of_the_commanded_rate_the_lagged_loop_is_the_kinematic_one(derivation):
    rng = np.random.default_rng(3)
    x, e, chi = rng.uniform(-150, 150, 64), rng.uniform(-40, 40, 64), rng.uniform(-math.pi, math.pi, 64)
    params = derivation.analysis.resolve({})
    free = PathEvaluator(derivation, params, MODEL, "numpy")(x, e, chi)
    wx, wy = MODEL.wind
    v_g = ground_speed(chi, MODEL.airspeed, wx, wy)
    cos_crab = crab_cosine(chi, MODEL.airspeed, wx, wy)
    command = load_program(derivation.program.subset(("chi_c",)), "numpy")
    law_params = {k: v for k, v in params.items() if k in derivation.program.param_names}
    commanded = params["alpha"] * (command(x, free["y"], chi, v_g, **law_params)["chi_c"] - chi)  # eq. (3)
    # wings level the course does not turn: the lagged rate lacks all of the commanded one
    level = _lagged(derivation, x, e, chi, np.zeros_like(x))
    np.testing.assert_allclose(level["rate_correction"], -commanded, atol=1e-12)
    phi = np.arctan(v_g * commanded / (GRAVITY * cos_crab))  # the coordinated-turn bank of that rate
    out = _lagged(derivation, x, e, chi, phi)
    np.testing.assert_allclose(out["rate_correction"], 0.0, atol=1e-9)
    for key in ("vdot", "v2dot", "chi_tilde_dot", "e_dot", "chi_tilde"):
        np.testing.assert_allclose(out[key], free[key], rtol=1e-9, atol=1e-9)
    # and at another bank the composite V-dot moves by mu chi~ times the course-rate difference
    other = _lagged(derivation, x, e, chi, phi + 0.1)
    expected = GRAVITY / v_g * (np.tan(phi + 0.1) - np.tan(phi)) * cos_crab
    np.testing.assert_allclose(other["vdot"] - free["vdot"], params["mu"] * free["chi_tilde"] * expected, rtol=1e-8, atol=1e-9)


def test_sample_vdot_samples_the_bank_of_a_lagged_model(derivation):
    limited = Model.from_degrees(10.0, 5.0, 30.0, bank_limit_deg=30.0, roll_tau=0.5)
    got = sample_vdot_numpy(derivation, 2000, BOX, limited, seed=4, chunk=512)
    assert set(got.state) == {"x", "e_sample", "chi", "phi"} and abs(got.state["phi"]) <= math.radians(30.0)
    assert got.samples == 2000 and got.nonfinite == 0 and got.positive > 0
    try:
        compiled = sample_vdot(derivation, 2000, BOX, limited, seed=4, chunk=512, threads=1)
    except CompilerUnavailable:
        pytest.skip("no C compiler")
    assert compiled.max == pytest.approx(got.max, rel=1e-12) and compiled.positive == got.positive


def test_sample_vdot_refuses_what_it_does_not_sample(derivation):
    with pytest.raises(ParameterError, match="no a_max, bank limit or roll lag"):
        sample_vdot_numpy(derivation, 10, BOX, Model(bank_limit=0.5))
    with pytest.raises(ParameterError, match="roll-lagged model without a_max"):
        sample_vdot_numpy(derivation, 10, BOX, Model(roll_tau=0.5, a_max=5.0))
    assert bank_range(LAGGED) == pytest.approx((-math.radians(60.0), math.radians(60.0)))
