"""One engine for a run: ``simulate`` records the compiled kernel's run, the scalar loop's to ~1e-9, and says when it did not."""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

import acvf_design.sim.simulate as simulate_module
from acvf_design.codegen.compiler import CompilerUnavailable, compiler_available
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws.derive import derive
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import simulate

needs_compiler = pytest.mark.skipif(not compiler_available(), reason="no C compiler")

SINE = "10*sin(0.05*x)"
START = (-100.0, -20.0, math.pi / 2)
MODEL = Model.from_degrees(10.0, 5.0, 30.0)
#: A stateful law (the closest-point parameter is carried from sample to sample) and an implicit curve.
ELLIPSE = "parametric: 60*cos(t), 30*sin(t); t in [0, 2*pi]"
CIRCLE = "implicit: x**2 + y**2 - 50**2"
CASES = {
    "explicit": (SINE, START, 3.0),
    "parametric": (ELLIPSE, (90.0, 10.0, math.pi / 2), 3.0),
    "implicit": (CIRCLE, (0.0, -70.0, 0.0), 3.0),
}
TOL = 1e-9


@cache
def _derivation(path: str):
    return derive(parse_path(path), "proposed")


@cache
def _scalar(case: str):
    path, start, duration = CASES[case]
    return simulate(_derivation(path), start=start, model=MODEL, duration=duration, engine="scalar")


def _assert_same_metrics(got, ref) -> None:
    for field in dataclasses.fields(ref):
        a, b = getattr(got, field.name), getattr(ref, field.name)
        if b is None or isinstance(b, bool):
            assert a == b, field.name
        else:
            assert a == pytest.approx(b, rel=TOL, abs=TOL), field.name


def _assert_same_samples(run, ref) -> None:
    steps = np.rint(run.history["t"] / ref.dt).astype(int)
    assert set(run.history) == set(ref.history)
    for key, values in run.history.items():
        np.testing.assert_allclose(values, ref.history[key][steps], rtol=TOL, atol=TOL, err_msg=key)


@needs_compiler
@pytest.mark.parametrize("case", list(CASES))
def test_the_kernel_recorded_run_is_the_scalar_run(case):
    path, start, duration = CASES[case]
    ref = _scalar(case)
    assert ref.engine == "scalar: asked for (engine='scalar')"
    run = simulate(_derivation(path), start=start, model=MODEL, duration=duration)
    assert run.engine == "compiled" and run.history["t"].size == ref.history["t"].size
    assert run.params == ref.params and run.start == ref.start and run.dt == ref.dt
    _assert_same_metrics(run.metrics, ref.metrics)
    _assert_same_samples(run, ref)


@needs_compiler
def test_a_sparse_record_keeps_the_full_runs_metrics_and_the_steps_around_settling():
    ref = _scalar("explicit")
    run = simulate(_derivation(SINE), start=START, model=MODEL, duration=3.0, record_dt=0.1, record_times=[0.55])
    assert run.engine == "compiled" and run.metrics == simulate(_derivation(SINE), start=START, model=MODEL, duration=3.0).metrics
    _assert_same_metrics(run.metrics, ref.metrics)
    _assert_same_samples(run, ref)
    t = run.history["t"]
    on_grid = np.isclose(np.mod(t / 0.1 + 0.5, 1.0), 0.5, atol=1e-6)
    assert np.count_nonzero(on_grid) == 31 and 0.55 in np.round(t, 9)
    if ref.metrics.settled and ref.metrics.settling_time_s > 0:
        settle = ref.metrics.settling_time_s
        assert np.any((t < settle) & (t > settle - ref.dt)) and np.any((t > settle) & (t < settle + ref.dt))
    metrics_only = simulate(_derivation(SINE), start=START, model=MODEL, duration=3.0, record_dt=3.0)
    assert metrics_only.metrics == run.metrics and metrics_only.history["t"].size <= 4


def test_a_roll_lag_is_flown_by_the_compiled_kernel_as_the_scalar_loop_flies_it():
    lagged = dataclasses.replace(MODEL, bank_limit=math.radians(40.0), roll_tau=0.3)
    run = simulate(SINE, "proposed", START, lagged, duration=0.2, record_dt=0.05)
    scalar = simulate(SINE, "proposed", START, lagged, duration=0.2, engine="scalar")
    assert run.engine == "compiled" and run.history["t"].size == 5
    _assert_same_metrics(run.metrics, scalar.metrics)
    assert np.allclose(run.history["phi"], scalar.history["phi"][::50], rtol=0, atol=1e-13)


def test_a_path_undefined_within_reach_is_flown_by_the_scalar_loop_with_its_error():
    with pytest.raises(PathDomainError, match="undefined"):
        simulate("sqrt(60 - x)", "proposed", (50.0, 0.0, 0.0), MODEL, duration=3.0)
    run = simulate("sqrt(60 - x)", "proposed", (50.0, 0.0, math.pi), MODEL, duration=1.0)  # flying away from x = 60
    assert run.engine.startswith("scalar: the path is undefined within reach of the start")


def test_without_a_compiler_the_scalar_loop_flies_and_says_why(monkeypatch):
    def no_compiler(*args, **kwargs):
        raise CompilerUnavailable("no C compiler found (set ACVF_CC, or install gcc or clang)")

    monkeypatch.setattr(simulate_module, "model_kernel", no_compiler)
    run = simulate(SINE, "proposed", START, MODEL, duration=0.1)
    assert run.engine == "scalar: no C compiler found (set ACVF_CC, or install gcc or clang)"
    assert run.metrics == simulate(SINE, "proposed", START, MODEL, duration=0.1, engine="scalar").metrics
    with pytest.raises(ParameterError, match="cannot fly this run: no C compiler"):
        simulate(SINE, "proposed", START, MODEL, duration=0.1, engine="compiled")


@needs_compiler
def test_a_failed_kernel_run_falls_back_to_the_scalar_run(monkeypatch):
    def failed(derivation, state, n_steps, dt):
        raise simulate_module._KernelCannotRun("the kernel run failed: undefined or not finite at x = 1, y = 2 (t = 0.05 s)")

    monkeypatch.setattr(simulate_module, "_kernel_metrics", failed)
    run = simulate(SINE, "proposed", START, MODEL, duration=0.1)
    assert run.engine == "scalar: the kernel run failed: undefined or not finite at x = 1, y = 2 (t = 0.05 s)"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"engine": "numpy"}, "engine must be one of auto, compiled, scalar"),
        ({"record_dt": 0.0}, "record_dt must be positive"),
        ({"record_times": [float("nan")]}, "record_times must be finite"),
    ],
)
def test_bad_engine_options_are_one_line_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate(SINE, "proposed", START, MODEL, duration=0.1, **kwargs)
