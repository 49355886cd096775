"""A stateful law (the figure-eight's closest-point parameter ``w``) on the compiled batch kernel: the scalar run's numbers."""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from acvf_design.codegen.c_kernel import BATCH_ARRAYS, batch_source
from acvf_design.codegen.compiler import compiler_available
from acvf_design.geometry.parametric import closest_parameter
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import parse_path
from acvf_design.sim.batch import batch_kernel
from acvf_design.sim.closed_loop import Unsupported, check_supported, closed_loop_program
from acvf_design.sim.loop import ClosedLoop
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import _recorded_terms, simulate, simulate_batch

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler")

EIGHT = "parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]"
START = (90.0, 40.0, math.pi)  # the general-curves study's start
#: A start whose closest point jumps across the curve (the law reseeds its projection) within the run.
RESEED_START = (0.0, -20.0, math.pi / 2)
DURATION = 2.0
DT = 0.001
TOL = 1e-9


@cache
def _derivation(direction: str) -> Derivation:
    return derive(parse_path(EIGHT, direction=direction), "proposed")


@cache
def _scalar(direction: str, start: tuple[float, float, float]):
    return simulate(_derivation(direction), start=start, model=Model(), duration=DURATION, dt=DT, engine="scalar")


def _assert_metrics_equal(got, ref) -> None:
    for field in dataclasses.fields(ref):
        key = field.name
        a, b = getattr(got, key), getattr(ref, key)
        if b is None or isinstance(b, bool):
            assert a == b, key
        else:
            assert a == pytest.approx(b, rel=TOL, abs=1e-12), key


def _assert_history_equal(rec, ref) -> None:
    steps = np.rint(rec.history["t"] / DT).astype(int)
    assert steps[0] == 0 and steps[-1] == round(DURATION / DT)
    for key, values in rec.history.items():
        want = np.asarray(ref.history[key])[steps]
        np.testing.assert_allclose(values, want, rtol=TOL, atol=TOL, err_msg=key)


@pytest.mark.parametrize("direction", ["ccw", "cw"])
def test_figure_eight_on_the_kernel_is_the_scalar_run(direction):
    ref = _scalar(direction, START)
    batch = simulate_batch(_derivation(direction), starts=[START], model=Model(), duration=DURATION, dt=DT, backend="compiled")
    _assert_metrics_equal(batch.metrics[0], ref.metrics)
    for record_dt in (0.05, None):  # every 50 ms (and around the settling time), then every step
        rec = simulate(_derivation(direction), start=START, model=Model(), duration=DURATION, dt=DT, record_dt=record_dt)
        assert rec.engine == "compiled"  # recorded from the kernel run, not the scalar fallback
        assert (rec.history["t"].size < ref.history["t"].size) == (record_dt is not None)
        _assert_metrics_equal(rec.metrics, ref.metrics)
        _assert_history_equal(rec, ref)


def test_a_reseeding_start_carries_w_as_the_scalar_run():
    ref = _scalar("ccw", RESEED_START)
    assert np.sum(ref.history["reseeded"][1:] > 0.5) >= 1  # the case this test is about
    derivation = _derivation("ccw")
    kernel = batch_kernel(derivation)
    loop = ClosedLoop(derivation, Model(), {})
    values = dict(loop.params, model_w_x=loop.wind_x, model_w_y=loop.wind_y, model_v_a=loop.airspeed)
    n_steps = round(DURATION / DT)
    marks = np.arange(n_steps + 1)
    out = kernel.run(np.array([RESEED_START]), values, n_steps, DT, threads=1, record_at=marks)
    assert out.recorded.shape == (marks.size, 1, 5)
    w = out.recorded[:, 0, 4]
    # the seed is the scalar run's (a dense global search); then each sample starts from the last one's w_star
    assert w[0] == closest_parameter(derivation.spec, RESEED_START[0], RESEED_START[1])
    np.testing.assert_allclose(w[1:], ref.history["w_star"][:-1], rtol=TOL, atol=TOL)
    assert out["w"][0] == pytest.approx(ref.history["w_star"][-1], rel=TOL, abs=TOL)  # the last sample carries too
    rec = simulate(derivation, start=RESEED_START, model=Model(), duration=DURATION, dt=DT, record_dt=0.01)
    assert rec.engine == "compiled"
    _assert_metrics_equal(rec.metrics, ref.metrics)
    _assert_history_equal(rec, ref)
    with pytest.raises(ValueError, match="carried w"):
        _recorded_terms(loop, out.recorded[:, 0, :3], out.recorded[:, 0, 3], marks, DT, last_is_final=True)


def test_a_batch_of_starts_is_each_scalar_run():
    starts = [START, RESEED_START, (-70.0, 10.0, 0.3)]
    batch = simulate_batch(_derivation("cw"), starts=starts, model=Model(), duration=DURATION, dt=DT, backend="compiled")
    for j, start in enumerate(starts):
        ref = _scalar("cw", start)
        _assert_metrics_equal(batch.metrics[j], ref.metrics)
        assert tuple(batch.final_state[j]) == pytest.approx((ref.history["x"][-1], ref.history["y"][-1], ref.history["chi"][-1]), rel=TOL)


def test_only_stateful_programs_get_the_w_array():
    stateless = closed_loop_program(derive("10*sin(0.05*x)", "proposed"))
    assert not stateless.stateful and [s.name for s in stateless.program.inputs] == ["x", "y", "chi"]
    source = batch_source(stateless.program)
    assert "w_prev" not in source and "w_a" not in source and f"#define ACVF_N_ARRAYS {len(BATCH_ARRAYS)}\n" in source
    derivation = _derivation("ccw")
    with pytest.raises(Unsupported, match="w_prev"):
        check_supported(derivation)  # the default refuses it: a caller must carry w itself
    check_supported(derivation, allow_state=True)
    stateful = closed_loop_program(derivation, allow_state=True)
    assert stateful.stateful and stateful.program.outputs[-1] == "w_star"
    assert f"#define ACVF_N_ARRAYS {len(BATCH_ARRAYS) + 1}\n" in batch_source(stateful.program)
    assert batch_kernel(derivation).arrays == BATCH_ARRAYS + ("w",)
    # a program taking w_prev without returning w_star cannot be carried
    program = derivation.program
    broken = dataclasses.replace(derivation, program=dataclasses.replace(program, outputs=tuple(o for o in program.outputs if o != "w_star")))
    with pytest.raises(Unsupported, match="w_star"):
        check_supported(broken, allow_state=True)
