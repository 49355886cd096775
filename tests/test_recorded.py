"""A kernel run that stops at chosen steps to record the state: the same run, the scalar run's states."""

from __future__ import annotations

import numpy as np
import pytest

from acvf_design.codegen.compiler import compiler_available
from acvf_design.laws.derive import derive
from acvf_design.sim.batch import batch_kernel
from acvf_design.sim.loop import ClosedLoop
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import simulate

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler")

STEPS = 800
DT = 0.001


def _setup(law: str = "nelson"):
    scen = load_scenario("table1")
    derivation = derive(scen.path, law)
    kernel = batch_kernel(derivation)
    loop = ClosedLoop(derivation, scen.model, {})
    values = dict(loop.params, model_w_x=loop.wind_x, model_w_y=loop.wind_y, model_v_a=loop.airspeed)
    return scen, kernel, values


def test_recording_stops_do_not_change_the_run():
    _, kernel, values = _setup()
    starts = np.array([[-100.0, -20.0, np.pi / 2], [-80.0, 30.0, 0.0]])
    plain = kernel.run(starts, values, STEPS, DT, threads=1)
    marks = np.array([0, 1, 7, 250, 799, STEPS])
    stopped = kernel.run(starts, values, STEPS, DT, threads=1, record_at=marks)
    assert plain.recorded is None and stopped.recorded.shape == (marks.size, 2, 4)
    for name, arr in plain.arrays.items():
        np.testing.assert_array_equal(arr, stopped[name], err_msg=name)
    np.testing.assert_array_equal(stopped.recorded[0, :, :3], starts)
    np.testing.assert_array_equal(stopped.recorded[-1, :, 0], plain["x"])
    np.testing.assert_array_equal(stopped.recorded[-1, :, 3], plain["J"])


def test_recorded_states_are_the_scalar_runs_at_those_steps():
    scen, kernel, values = _setup()
    marks = np.array([0, 3, 100, 401, STEPS])
    out = kernel.run(np.array([scen.start]), values, STEPS, DT, threads=1, record_at=marks)
    run = simulate(scen.path, "nelson", scen.start, scen.model, duration=STEPS * DT, dt=DT, engine="scalar")
    for col, key in enumerate(("x", "y", "chi", "effort")):
        np.testing.assert_allclose(out.recorded[:, 0, col], run.history[key][marks], rtol=1e-11, atol=1e-11, err_msg=key)


@pytest.mark.parametrize("marks", [[5, 3], [-1, 2], [0, STEPS + 1], [2, 2]])
def test_record_at_must_be_increasing_steps_of_the_run(marks):
    scen, kernel, values = _setup()
    with pytest.raises(ValueError, match="record_at"):
        kernel.run(np.array([scen.start]), values, STEPS, DT, record_at=np.array(marks))
