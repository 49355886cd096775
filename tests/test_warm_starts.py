"""The OCP's warm-start runs (acvf_design.analysis.ocp.warm_starts.simulate_law): flown on the compiled kernel with the history
recorded every RECORD_DT, the same metrics and node guesses as the scalar run's; the scalar run where the kernel cannot fly it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acvf_design.analysis.ocp import Transcription, law_runs
from acvf_design.analysis.ocp.warm_starts import guess_from_history, simulate_law
from acvf_design.codegen.compiler import compiler_available
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import RECORD_DT, TABLE1_START, simulate

PATH = "10*sin(0.05*x)"
MODEL = Model.from_degrees(10.0, 5.0, 30.0)
HORIZON = 6.0
DT = 2e-3


@pytest.mark.parametrize("law", ["proposed", "nelson"])
def test_a_warm_start_has_the_scalar_runs_metrics_and_node_guess(law):
    spec = parse_path(PATH)
    run = simulate_law(spec, law, TABLE1_START, MODEL, {}, HORIZON, DT)
    scalar = simulate(spec, law, TABLE1_START, MODEL, duration=HORIZON, dt=DT, engine="scalar")
    assert run.error is None and run.sim is not None
    got, want = run.sim.metrics, scalar.metrics
    assert got.settled == want.settled
    assert got.control_effort == pytest.approx(want.control_effort, rel=1e-9)
    if want.settling_time_s is not None:
        assert got.settling_time_s == pytest.approx(want.settling_time_s, abs=1e-9)
    # the guess at the OCP's nodes (40 ms apart) reads the same states from either history
    tr = Transcription(spec, MODEL, HORIZON, int(round(HORIZON / 0.04)))
    np.testing.assert_allclose(guess_from_history(tr, run.sim.history), guess_from_history(tr, scalar.history), rtol=1e-9, atol=1e-9)
    if compiler_available():  # recorded every RECORD_DT (plus the steps around the settling time), not every step
        t = run.sim.history["t"]
        assert t.size < scalar.history["t"].size / 5
        assert t[-1] == pytest.approx(HORIZON)
        on_grid = np.isclose(np.mod(t / RECORD_DT + 0.5, 1.0), 0.5, atol=1e-6)
        assert np.count_nonzero(on_grid) == int(round(HORIZON / RECORD_DT)) + 1


def test_a_lagged_warm_start_is_the_kernel_run_recorded_at_the_nodes():
    lagged = Model(MODEL.airspeed, MODEL.wind_speed, MODEL.wind_direction, None, math.radians(45.0), 0.3)  # a roll lag
    spec = parse_path(PATH)
    run = simulate_law(spec, "proposed", TABLE1_START, lagged, {}, 2.0, DT)
    scalar = simulate(spec, "proposed", TABLE1_START, lagged, duration=2.0, dt=DT, engine="scalar")
    assert run.sim is not None and run.sim.engine == "compiled"
    every = np.searchsorted(scalar.history["t"], run.sim.history["t"])
    np.testing.assert_allclose(run.sim.history["x"], scalar.history["x"][every], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.sim.history["phi"], scalar.history["phi"][every], rtol=0, atol=1e-12)
    assert run.sim.metrics.control_effort == pytest.approx(scalar.metrics.control_effort, rel=1e-12)


def test_a_law_that_fails_is_recorded_with_one_line():
    (run,) = law_runs(PATH, TABLE1_START, MODEL, 1.0, ["proposed"], {"proposed": {"k": -1.0}}, dt=DT)
    assert run.sim is None and run.error is not None
    assert "\n" not in run.error and run.error.split(":")[0].endswith("Error")
