"""Compiled kernels: the same numbers as the NumPy path (1e-12), cached builds, the fallback without a compiler.

The NumPy path (``simulate_batch(..., backend="numpy")``, the generated NumPy functions) is the
reference; every comparison runs both on the same inputs. Kernels are compiled once per machine
into the cache folder, so only a first run pays for the builds.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import sympy as sp

from acvf_design.analysis.sampling import sample_vdot, sampling_program
from acvf_design.codegen import compiler
from acvf_design.codegen.c_kernel import ProgramKernel, program_kernel
from acvf_design.codegen.load import load_program
from acvf_design.errors import AcvfError, ParameterError
from acvf_design.laws.derive import derive
from acvf_design.program import Program
from acvf_design.sim import batch as batch_module
from acvf_design.sim.batch import BatchKernel, batch_kernel
from acvf_design.sim.closed_loop import AIRSPEED, WIND_X, WIND_Y, Unsupported, check_supported
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import TABLE1_START, simulate, simulate_batch

pytestmark = pytest.mark.skipif(not compiler.compiler_available(), reason="no C compiler on this machine")

PATH = "10*sin(0.05*x)"
MODEL = Model.from_degrees(10.0, 5.0, 30.0)
TOL = 1e-12
METRIC_KEYS = ("settling_time_s", "control_effort", "peak_accel", "overshoot_m", "rms_error_after_settling_m", "final_error_m")


def starts(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = np.column_stack([rng.uniform(-150, -50, n), rng.uniform(-40, 40, n), rng.uniform(-math.pi, math.pi, n)])
    out[0] = TABLE1_START
    return out


def worst_difference(compiled, reference) -> float:
    """Largest relative difference (scale max(1, |ref|)) over every metric of every case; None must match None."""
    worst = 0.0
    for a, b in zip(compiled.metrics, reference.metrics, strict=True):
        assert (a is None) == (b is None)
        if a is None:
            continue
        assert a.settled == b.settled
        for key in METRIC_KEYS:
            va, vb = getattr(a, key), getattr(b, key)
            assert (va is None) == (vb is None), key
            if vb is not None:
                worst = max(worst, abs(va - vb) / max(1.0, abs(vb)))
    return worst


def test_batch_matches_numpy_proposed_with_per_case_gains_and_wind():
    n = 12
    rng = np.random.default_rng(1)
    params = {"k": rng.uniform(0.05, 0.3, n), "eta": rng.uniform(0.5, 2.0, n)}
    wind = (rng.uniform(-4, 4, n), rng.uniform(-4, 4, n))
    kw = dict(params=params, duration=5.0, wind=wind, airspeed=rng.uniform(9, 12, n))
    ref = simulate_batch(PATH, "proposed", starts(n), MODEL, backend="numpy", **kw)
    out = simulate_batch(PATH, "proposed", starts(n), MODEL, backend="compiled", **kw)
    assert sum(m.settled for m in ref.metrics) >= 3  # settling times (interpolated crossings) are compared too
    assert worst_difference(out, ref) <= TOL
    assert np.allclose(out.final_state, ref.final_state, rtol=TOL, atol=TOL * 100)
    assert out.failures == ref.failures == [None] * n


@pytest.mark.parametrize("law", ["nelson", "lqr"])
def test_batch_matches_numpy_baseline_laws(law):
    ref = simulate_batch(PATH, law, starts(6, 2), MODEL, duration=2.0, backend="numpy")
    out = simulate_batch(PATH, law, starts(6, 2), MODEL, duration=2.0, backend="compiled")
    assert worst_difference(out, ref) <= TOL
    assert np.max(np.abs(out.final_state - ref.final_state)) <= 1e-10


def test_table1_row_on_the_kernel_matches_the_single_run():
    single = simulate(PATH, "proposed", TABLE1_START, MODEL, duration=15.0)
    batch = simulate_batch(PATH, "proposed", [TABLE1_START], MODEL, duration=15.0, backend="compiled")
    m = batch.metrics[0]
    assert m.settled
    assert abs(m.settling_time_s - single.metrics.settling_time_s) <= TOL * 10
    assert abs(m.control_effort - single.metrics.control_effort) <= TOL * abs(single.metrics.control_effort)
    assert abs(m.settling_time_s - 4.2479) < 1e-4 and abs(m.control_effort - 342.749) < 1e-3  # what we reproduce (paper 4.24, 342.5)


@pytest.mark.parametrize("a_max", [None, 4.0])
def test_compiled_and_numpy_batches_equal_the_scalar_rk4_step_path(a_max):
    # simulate() steps every case with sim.integrators.rk4_step on floats; the kernels print their own stages.
    model = Model.from_degrees(10.0, 5.0, 30.0, a_max=a_max)
    s = starts(4, 8)
    singles = [simulate(PATH, "proposed", tuple(row), model, duration=2.0) for row in s]
    scalar_final = np.array([[run.history[k][-1] for k in ("x", "y", "chi")] for run in singles])
    for backend in ("numpy", "compiled"):
        batch = simulate_batch(PATH, "proposed", s, model, duration=2.0, backend=backend)
        assert np.max(np.abs(batch.final_state - scalar_final)) <= 1e-10, backend
        for got, run in zip(batch.metrics, singles, strict=True):
            assert got.control_effort == pytest.approx(run.metrics.control_effort, rel=1e-11), backend
            assert got.peak_accel == pytest.approx(run.metrics.peak_accel, rel=1e-11), backend


def test_acceleration_limit_matches_numpy():
    model = Model.from_degrees(10.0, 5.0, 30.0, a_max=3.0)
    ref = simulate_batch("0.008*x**2", "proposed", starts(8, 3), model, duration=2.0, backend="numpy")
    out = simulate_batch("0.008*x**2", "proposed", starts(8, 3), model, duration=2.0, backend="compiled")
    assert max(m.peak_accel for m in ref.metrics) == pytest.approx(3.0)  # the limit is active
    assert worst_difference(out, ref) <= TOL


def test_failures_are_reported_as_on_numpy():
    # y = sqrt(x + 120) is undefined for x < -120: the second case, 2 m away and flying there (chi = 180 deg), fails
    # (at t = 0.37 s); the first flies on to the end.
    s = np.array([[-100.0, 3.0, 0.0], [-118.0, 3.0, math.pi]])
    ref = simulate_batch("sqrt(x + 120)", "proposed", s, MODEL, duration=1.0, backend="numpy")
    out = simulate_batch("sqrt(x + 120)", "proposed", s, MODEL, duration=1.0, backend="compiled")
    assert ref.failures[0] is None and ref.failures[1] is not None
    assert out.failures == ref.failures
    assert out.metrics[1] is None and out.metrics[0] is not None
    assert worst_difference(out, ref) <= TOL
    assert np.array_equal(np.isnan(out.final_state), np.isnan(ref.final_state))


def test_threads_give_identical_results_and_progress_is_reported():
    d = derive(PATH)
    kernel = batch_kernel(d)
    wx, wy = MODEL.wind
    values = {**d.program.defaults(), WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: 10.0}
    s = starts(300, 4)
    calls = []
    one = kernel.run(s, values, 200, 1e-3, threads=1)
    two = kernel.run(s, values, 200, 1e-3, threads=2, progress=lambda i, n: calls.append((i, n)))
    for name, arr in one.arrays.items():
        assert np.array_equal(arr, two[name], equal_nan=True), name
    assert calls[-1] == (200, 200) and len(calls) > 10
    assert [i for i, _ in calls] == sorted(i for i, _ in calls)


@pytest.mark.parametrize("bank_limited", [False, True])
def test_scalar_baseline_agrees_with_the_vectorised_kernel(bank_limited):
    """The scalar-C build of the same loop; numba's kernel is compared with it in acvf bench's test (its JIT build is slow)."""
    from acvf_design.sim.closed_loop import BANK_LIMIT

    d = derive(PATH)
    wx, wy = MODEL.wind
    values = {**d.program.defaults(), WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: 10.0}
    if bank_limited:
        values[BANK_LIMIT.name] = math.radians(30.0)
    s = starts(16, 5)
    vec = batch_kernel(d, bank_limited=bank_limited).run(s, values, 300, 1e-3)
    scalar = BatchKernel(d, variant="scalar", bank_limited=bank_limited).run(s, values, 300, 1e-3)
    for name in ("x", "y", "chi", "J", "peak", "last_e", "peak_bank", "sat_count"):
        assert np.allclose(scalar[name], vec[name], rtol=TOL, atol=TOL), name
    assert (np.max(vec["sat_count"]) > 0) == bank_limited


def test_program_kernel_matches_generated_numpy():
    d = derive(PATH)
    analysis = d.analysis
    rng = np.random.default_rng(6)
    n = 20000
    x, y, chi, v_g = rng.uniform(-150, 150, n), rng.uniform(-40, 40, n), rng.uniform(-math.pi, math.pi, n), rng.uniform(5, 15, n)
    params = analysis.defaults()
    ref = load_program(analysis)(x, y, chi, v_g, **params)
    kernel = program_kernel(analysis)
    out = kernel(x, y, chi, v_g, **params)
    per_element = kernel(x, y, chi, v_g, **{**params, "k": np.full(n, 0.12), "mu": np.full(n, 1.0)})
    for name in analysis.outputs:
        scale = np.maximum(1.0, np.abs(ref[name]))
        assert np.max(np.abs(out[name] - ref[name]) / scale) <= TOL, name
        assert np.array_equal(per_element[name], out[name]), name
    scalar = kernel(1.0, 2.0, 0.3, 10.0, **params)
    assert scalar["vdot"].shape == () and scalar["vdot"] == pytest.approx(float(ref_at(analysis, 1.0, 2.0, 0.3, 10.0)), rel=TOL)
    with pytest.raises(TypeError):
        kernel(x, y, chi, **params)


def ref_at(analysis: Program, x: float, y: float, chi: float, v_g: float) -> float:
    return load_program(analysis)(np.array([x]), np.array([y]), np.array([chi]), np.array([v_g]), **analysis.defaults())["vdot"][0]


def splitmix_uniform(seed: int, counter: np.ndarray) -> np.ndarray:
    """The kernel's generator, in NumPy: splitmix64 of the counter, top 53 bits as a double in [0, 1)."""
    with np.errstate(over="ignore"):
        z = np.uint64(seed) + (counter.astype(np.uint64) + np.uint64(1)) * np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z ^= z >> np.uint64(31)
    return (z >> np.uint64(11)).astype(np.int64).astype(float) * 2.0**-53


def test_vdot_sampler_finds_the_numpy_maximum_whatever_the_chunking():
    d = derive(PATH)
    box = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi))
    n, seed = 30000, 7
    res = sample_vdot(d, n, box, MODEL, seed=seed, chunk=4096, threads=2)
    other = sample_vdot(d, n, box, MODEL, seed=seed, chunk=999, threads=1)
    assert (res.max, res.state, res.positive) == (other.max, other.state, other.positive)
    # the same states in NumPy: counter 3 s + axis
    idx = np.arange(n, dtype=np.int64)
    pts = [lo + (hi - lo) * splitmix_uniform(seed, 3 * idx + axis) for axis, (lo, hi) in enumerate(box)]
    program = sampling_program(d)
    wx, wy = MODEL.wind
    ref = load_program(program)(*pts, **{**program.defaults(), WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: 10.0})["vdot"]
    best = int(np.argmax(ref))
    assert res.max == pytest.approx(float(ref[best]), rel=TOL)
    assert res.state == {"x": pts[0][best], "e_sample": pts[1][best], "chi": pts[2][best]}
    assert res.positive == int(np.count_nonzero(ref > 0)) and res.nonfinite == 0 and res.samples == n


def test_builds_are_cached_by_source_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("ACVF_CACHE_DIR", str(tmp_path))
    x = sp.Symbol("x", real=True)
    program = Program("tiny", (x,), (), ((sp.Symbol("out", real=True), sp.sin(x) + x**2),), ("out",))
    first = ProgramKernel(program)
    assert first(np.array([0.5]))["out"][0] == pytest.approx(math.sin(0.5) + 0.25, rel=TOL)
    libraries = list((tmp_path / "kernels").glob("program_*.so"))
    assert len(libraries) == 1
    monkeypatch.setattr(compiler, "_LOADED", {})

    def no_compiler(cmd, cwd=None):
        raise AssertionError(f"compiler called: {cmd}")

    monkeypatch.setattr(compiler, "_run", no_compiler)
    again = ProgramKernel(program)  # loads the cached library: the compiler is not run
    assert again(np.array([0.5]))["out"][0] == first(np.array([0.5]))["out"][0]
    changed = Program("tiny", (x,), (), ((sp.Symbol("out", real=True), sp.cos(x)),), ("out",))
    with pytest.raises(AssertionError, match="compiler called"):
        ProgramKernel(changed)


def test_without_a_compiler_auto_falls_back_with_one_warning(monkeypatch):
    monkeypatch.setenv("ACVF_CC", "")
    compiler.toolchain.cache_clear()
    monkeypatch.setattr(compiler, "_LOADED", {})
    monkeypatch.setattr(compiler, "_WARNED", set())
    monkeypatch.setattr(batch_module, "_KERNELS", {})
    try:
        with pytest.raises(compiler.CompilerUnavailable):
            compiler.toolchain()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = simulate_batch(PATH, "proposed", starts(2), MODEL, duration=3.0, backend="auto")
            simulate_batch(PATH, "proposed", starts(2), MODEL, duration=3.0, backend="auto")
        messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
        assert len(messages) == 1 and "\n" not in messages[0] and "NumPy" in messages[0]
        assert all(m is not None for m in out.metrics)
        with pytest.raises(AcvfError, match="no C compiler"):
            simulate_batch(PATH, "proposed", starts(2), MODEL, duration=0.01, backend="compiled")
    finally:
        monkeypatch.undo()
        compiler.toolchain.cache_clear()


def test_backend_names_and_unsupported_programs():
    with pytest.raises(ParameterError, match="backend"):
        simulate_batch(PATH, "proposed", starts(1), MODEL, duration=0.01, backend="fast")
    d = derive(PATH)
    stateful = dataclasses.replace(d, program=dataclasses.replace(d.program, inputs=d.program.inputs + (sp.Symbol("w_prev", real=True),)))
    with pytest.raises(Unsupported):
        check_supported(stateful)


def test_verify_samples_on_the_kernels_as_on_numpy():
    from acvf_design.analysis.verify import VerifyOptions, verify

    kw = dict(samples=4096, refine=False, certify=False)
    ref = verify(PATH, "proposed", options=VerifyOptions(**kw, backend="numpy")).to_dict()
    out = verify(PATH, "proposed", options=VerifyOptions(**kw, backend="compiled")).to_dict()
    for part in ("composite", "manifold"):
        assert out[part]["max_vdot"] == pytest.approx(ref[part]["max_vdot"], rel=TOL, abs=TOL)
    ce_ref, ce_out = ref["composite"]["counterexample"], out["composite"]["counterexample"]
    assert (ce_ref is None) == (ce_out is None)
    if ce_ref is not None:
        assert (ce_out["x"], ce_out["y"], ce_out["chi"]) == pytest.approx((ce_ref["x"], ce_ref["y"], ce_ref["chi"]), rel=TOL)


def test_straight_line_code_from_the_disk_cache_prints_the_same_kernel(tmp_path, monkeypatch):
    from acvf_design.codegen import straight_line as common
    from acvf_design.codegen.c_kernel import batch_source, program_source
    from acvf_design.sim.closed_loop import closed_loop_program

    monkeypatch.setenv("ACVF_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(common, "_MEMO", {})
    program = closed_loop_program(derive("10*sin(0.05*x)", "carrot")).program
    reference = common._eliminate(program)
    cold = batch_source(program), program_source(program)
    (entry,) = (tmp_path / "cse").glob("*.json")
    monkeypatch.setattr(common, "_MEMO", {})
    warm_lines = common.straight_line(program)
    assert warm_lines == reference
    assert [sp.srepr(line.expr) for line in warm_lines] == [sp.srepr(line.expr) for line in reference]
    sources = sorted((tmp_path / "kernel_sources").glob("*.json"))
    assert len(sources) == 2
    for path in sources:
        path.unlink()
    assert (batch_source(program), program_source(program)) == cold  # printed again from the cached lines
    assert (batch_source(program), program_source(program)) == cold  # read back as printed
    kept = sources[0].read_text()
    sources[0].write_text(kept.replace("acvf_", "acvg_"))
    assert (batch_source(program), program_source(program)) == cold
    assert sources[0].read_text() == kept
    # a corrupted or stale entry is recomputed and rewritten, never used
    good = entry.read_text()
    checksum, body = good.split("\n", 1)
    for text in ("garbage", checksum + "\n" + body.replace("tmp1", "tmp9", 1), checksum + "\n" + body[:-5]):
        entry.write_text(text)
        monkeypatch.setattr(common, "_MEMO", {})
        assert common.straight_line(program) == reference
        assert entry.read_text() == good


def test_the_expression_store_loads_only_sympy_classes():
    from acvf_design.codegen import expr_store

    for data in ({"classes": ["os:system"], "nodes": [[0, "S"]]}, {"classes": ["sympy:Add"], "nodes": [[0, "node", [0]]]}, {}):
        with pytest.raises(expr_store.StoreError):
            expr_store.decode(data)
    x = sp.Symbol("x", real=True)
    expr = sp.Max(sp.Min(x, 1), -1) + sp.Float(0.1) * sp.sin(x) ** 2 - sp.Rational(1, 3) * sp.pi
    encoder = expr_store.Encoder()
    index = encoder.add(expr)
    assert sp.srepr(expr_store.decode(encoder.data())[index]) == sp.srepr(expr)


def test_evaluation_only_program_kernel_has_the_same_outputs_and_no_sampler():
    """load_program's compiled backend builds no sampler (most of a build); a kernel with one serves evaluation too."""
    from acvf_design.codegen import c_kernel as library
    from acvf_design.codegen.c_kernel import program_source
    from acvf_design.codegen.load import load_program
    from acvf_design.laws.derive import derive

    derivation = derive("10*sin(0.05*x)", "nelson")
    program = derivation.program
    plain = library.ProgramKernel(program, sampler=False)
    full = library.ProgramKernel(program, sampler=True)
    assert "acvf_sample_max" not in plain.source and "acvf_sample_max" in full.source
    assert program_source(program, sampler=True) == program_source(program)  # the default keeps the sampler
    x, y = np.meshgrid(np.linspace(-60.0, 60.0, 9), np.linspace(-30.0, 30.0, 7))
    params = {p.name: p.default for p in program.params}
    a, b = plain(x, y, 0.4, 11.0, **params), full(x, y, 0.4, 11.0, **params)
    for key in program.outputs:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    with pytest.raises(RuntimeError, match="without its sampler"):
        plain.sample_max(program.outputs[0], ((0.0, 1.0),) * len(program.inputs), params, 16)
    library._PROGRAM_KERNELS.pop((program, True, True), None)
    library._PROGRAM_KERNELS.pop((program, True, False), None)
    loaded = load_program(program, backend="compiled")
    assert isinstance(loaded, library.ProgramKernel) and not loaded.sampler
    sampling = library.program_kernel(program)  # asked with its sampler: built with it
    assert sampling.sampler and library.program_kernel(program, sampler=False) is sampling
