"""Generated code against the symbolic program: NumPy and scalar Python, C99 (compiled), CasADi.

The reference is the SymPy expression of each output (``Program.expression``: every earlier
assignment substituted) evaluated in 30-digit arithmetic at the exact binary value of each input.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from acvf_design.codegen.c99.source import c_sources
from acvf_design.codegen.casadi import casadi_function
from acvf_design.codegen.load import load_program
from acvf_design.codegen.python import numpy_source
from acvf_design.laws import REQUIRED_OUTPUTS
from acvf_design.laws.derive import Derivation, derive
from acvf_design.laws.generate import generated_folder
from acvf_design.program import Program

PAPER_PATHS = ("0.008*x**2", "0.0005*x**3 - 0.05*x**2 + 0.5*x", "10*sin(0.05*x)")
OTHER_PATHS = (
    "8*sin(0.04*x) + 3*cos(0.11*x + 1)",  # trigonometric
    "0.001*x**3 - 0.02*x**2 + 0.7*x - 5",  # polynomial
    "25*tanh(0.03*x)",  # tanh
    "sqrt(1 + 0.01*x**2) + 4*atan(0.02*x)",  # sqrt and atan
    "6*exp(-0.0002*x**2) + log(1 + 0.001*x**2)",  # exp and log
)
PATHS = PAPER_PATHS + OTHER_PATHS
#: Every output of the proposed law's program (the C files carry REQUIRED_OUTPUTS only).
ANGLE_OUTPUTS = ("chi_d", "chi_tilde")
#: asin(1 - E) loses up to sqrt(2 * 2**-53) rad once 1 - E rounds (derivations/eq07_desired_course.py).
ASIN_ERROR = 1.6e-8

COMPILER = shutil.which("gcc") or shutil.which("cc")
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-shared", "-fPIC"]


@cache
def derivation(text: str, law: str = "proposed") -> Derivation:
    return derive(text, law)


@cache
def reference_expressions(text: str, law: str = "proposed") -> tuple[dict[str, sp.Expr], dict[str, sp.Symbol]]:
    program = derivation(text, law).program
    symbols = {s.name: s for s in program.inputs} | {p.name: p.symbol for p in program.params}
    return {name: program.expression(name) for name in program.outputs}, symbols


def reference(text: str, values: dict[str, float], law: str = "proposed") -> dict[str, float]:
    """Every output at ``values`` in 30-digit arithmetic (inputs taken as their exact binary values)."""
    exprs, symbols = reference_expressions(text, law)
    substitution = {symbols[name]: sp.Float(value, 30) for name, value in values.items()}
    out = {}
    for name, expr in exprs.items():
        value = expr.xreplace(substitution).evalf(30)
        assert value.is_Number, (name, value)
        out[name] = float(value)
    return out


def tolerance(name: str, want: float, gains: dict[str, float]) -> float:
    """Allowed |generated - reference|: 1e-9 relative, plus the asin(1 - E) rounding where chi_d enters."""
    tol = 1e-9 * (1.0 + abs(want))
    if name in ANGLE_OUTPUTS:
        tol += ASIN_ERROR
    elif name in ("omega", "chi_c"):
        tol += ASIN_ERROR * gains["eta"] / gains["eps"] / (gains["alpha"] if name == "chi_c" else 1.0)
    return tol


def path_value(text: str, x: float) -> float:
    """f(x) from the generated scalar code (its e at y = 0)."""
    return load_program(derivation(text).program, backend="math")(x, 0.0, 0.0, 1.0, k=0.12, eta=1.0, eps=1.0, alpha=1.0)["e"]


def on_path(text: str, xs: np.ndarray, module: str = "numpy") -> np.ndarray:
    """y with the generated ``e(x, y)`` exactly 0, or NaN where no double does it.

    The generated e sums ``-y`` and the terms of f(x) in SymPy's order, so y = f(x) can miss 0 by an ulp.
    """
    fn = load_program(derivation(text).program, backend=module)
    gains = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0}

    def error(x: float, y: float) -> float:
        if module == "numpy":
            return float(np.asarray(fn(np.array([x]), np.array([y]), 0.0, 1.0, **gains)["e"])[0])
        return fn(x, y, 0.0, 1.0, **gains)["e"]

    ys = []
    for x in np.atleast_1d(xs).astype(float):
        y = error(x, 0.0)
        for _ in range(6):
            residual = error(x, y)
            if residual == 0.0:
                break
            y += residual
        candidates = [y]
        for direction in (math.inf, -math.inf):
            z = y
            for _ in range(4):
                z = math.nextafter(z, direction)
                candidates.append(z)
        ys.append(next((c for c in candidates if error(x, c) == 0.0), math.nan))  # nan: no double y gives e = 0
    return np.array(ys)


errors = st.one_of(
    st.just(0.0),
    st.sampled_from([1e4, -1e4, 1e-12, -1e-12, 300.0, -312.0]),
    st.floats(-1e4, 1e4, allow_nan=False),
    st.floats(-5.0, 5.0, allow_nan=False),
)
states = st.fixed_dictionaries(
    {
        "x": st.floats(-150.0, 150.0, allow_nan=False),
        "e": errors,
        "chi": st.floats(-math.pi, math.pi),
        "v_g": st.floats(0.5, 20.0),
        "k": st.floats(0.01, 1.0),
        "eta": st.floats(0.1, 3.0),
        "eps": st.floats(0.1, 2.0),
        "alpha": st.floats(0.3, 5.0),
    }
)


def _split(state: dict[str, float], text: str) -> tuple[tuple[float, float, float, float], dict[str, float]]:
    y = path_value(text, state["x"]) - state["e"]
    if state["e"] == 0.0:
        exact = float(on_path(text, np.array([state["x"]]), "math")[0])
        y = y if math.isnan(exact) else exact
    gains = {name: state[name] for name in ("k", "eta", "eps", "alpha")}
    return (state["x"], y, state["chi"], state["v_g"]), gains


@pytest.mark.parametrize("text", PATHS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(state=states)
def test_generated_python_equals_symbolic(text: str, state: dict[str, float]) -> None:
    (x, y, chi, v_g), gains = _split(state, text)
    want = reference(text, {"x": x, "y": y, "chi": chi, "v_g": v_g, **gains})
    # chi_tilde is discontinuous at +-pi (the wrap); states within rounding of the cut are not comparable.
    assume(abs(abs(want["chi_tilde"]) - math.pi) > 1e-6)
    program = derivation(text).program
    vector = load_program(program, backend="numpy")(np.array([x, x]), np.array([y, y]), chi, v_g, **gains)
    scalar = load_program(program, backend="math")(x, y, chi, v_g, **gains)
    for name in program.outputs:
        for got in (float(np.broadcast_to(vector[name], (2,))[0]), float(scalar[name])):
            assert math.isfinite(got), (name, got)
            assert abs(got - want[name]) <= tolerance(name, want[name], gains), (name, got, want[name])


@pytest.mark.parametrize("text", PATHS)
def test_no_nan_at_zero_and_large_error(text: str) -> None:
    program = derivation(text).program
    xs = np.linspace(-150.0, 150.0, 61)
    vector = load_program(program, backend="numpy")
    scalar = load_program(program, backend="math")
    gains = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0}
    f_x = np.asarray(vector(xs, 0.0, 0.0, 1.0, **gains)["e"])
    on = on_path(text, xs, "numpy")
    found = ~np.isnan(on)
    assert found.sum() >= 10 and found[30]  # x = 0 is among them
    zero_y = {"numpy": np.where(found, on, f_x), "math": on_path(text, xs[30:31], "math")[0]}
    for e in (0.0, 1e4, -1e4, 1e-300, -1e-300):
        for chi in (-math.pi, -1.0, 0.0, 2.0, math.pi):
            out = vector(xs, zero_y["numpy"] if e == 0.0 else f_x - e, chi, 10.0, **gains)
            for name in program.outputs:
                assert np.all(np.isfinite(out[name])), (name, e, chi)
            if e == 0.0:
                assert np.all(np.asarray(out["e"])[found] == 0.0)
                assert np.all(np.asarray(out["ddelta_de"])[found] == gains["k"])
                assert np.all((np.asarray(out["chi_d"]) == np.asarray(out["chi_t"]))[found])
            terms = scalar(float(xs[30]), zero_y["math"] if e == 0.0 else path_value(text, float(xs[30])) - e, chi, 10.0, **gains)
            assert all(math.isfinite(v) for v in terms.values())
            if e == 0.0:
                assert terms["e"] == 0.0 and terms["chi_d"] == terms["chi_t"] and terms["ddelta_de"] == gains["k"]


def test_scalar_module_raises_value_error_outside_the_domain() -> None:
    """The math backend raises ValueError (not a complex number or TypeError) where a power is undefined."""
    scalar = load_program(derive("x**1.5").program, backend="math")
    with pytest.raises(ValueError):
        scalar(-1.0, 0.0, 0.0, 10.0, k=0.12, eta=1.0, eps=1.0, alpha=1.0)
    assert math.isfinite(scalar(2.0, 0.0, 0.0, 10.0, k=0.12, eta=1.0, eps=1.0, alpha=1.0)["chi_c"])


# --------------------------------------------------------------------------- C99


class _Params(ctypes.Structure):
    _fields_ = [(name, ctypes.c_double) for name in ("k", "eta", "eps", "alpha")]


class _Terms(ctypes.Structure):
    _fields_ = [(name, ctypes.c_double) for name in REQUIRED_OUTPUTS]


def _compile(program: Program, folder: Path) -> ctypes.CDLL:
    assert COMPILER is not None
    c_text, h_text = c_sources(program.subset(REQUIRED_OUTPUTS), header_file="guidance.h")
    (folder / "guidance.c").write_text(c_text)
    (folder / "guidance.h").write_text(h_text)
    library = folder / "libguidance.so"
    run = subprocess.run([COMPILER, *CFLAGS, "-o", str(library), str(folder / "guidance.c"), "-lm"], capture_output=True, text=True)
    assert run.returncode == 0 and not run.stderr, run.stderr
    lib = ctypes.CDLL(str(library))
    lib.acvf_guidance.argtypes = [ctypes.c_double] * 4 + [ctypes.POINTER(_Params), ctypes.POINTER(_Terms)]
    lib.acvf_guidance.restype = None
    return lib


def _random_states(text: str, n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    xs = rng.uniform(-150, 150, n)
    es = np.concatenate([[0.0, 1e4, -1e4, 312.0, -1e-12], rng.normal(0, 50, n - 5)])
    ys = np.array([path_value(text, x) for x in xs]) - es
    chis = np.concatenate([[math.pi, -math.pi], rng.uniform(-math.pi, math.pi, n - 2)])
    speeds = rng.uniform(1, 20, n)
    return xs, ys, chis, speeds


@pytest.mark.skipif(COMPILER is None, reason="no C compiler (gcc or cc) on PATH")
@pytest.mark.parametrize("text", PATHS)
def test_generated_c_equals_python(text: str, tmp_path: Path) -> None:
    program = derivation(text).program
    lib = _compile(program, tmp_path)
    gains = {"k": 0.2, "eta": 1.3, "eps": 0.7, "alpha": 1.9}
    params = _Params(**gains)
    xs, ys, chis, speeds = _random_states(text, 200, seed=len(text))
    want = load_program(program)(xs, ys, chis, speeds, **gains)
    out = _Terms()
    for i in range(len(xs)):
        lib.acvf_guidance(xs[i], ys[i], chis[i], speeds[i], ctypes.byref(params), ctypes.byref(out))
        for name in REQUIRED_OUTPUTS:
            expected = float(np.broadcast_to(want[name], xs.shape)[i])
            got = getattr(out, name)
            assert abs(got - expected) <= 1e-12 * (1 + abs(expected)), (name, i, got, expected)


def test_generated_c_has_the_contract_api() -> None:
    c_text, h_text = generated_folder(derivation(PAPER_PATHS[0]))["guidance.c"], generated_folder(derivation(PAPER_PATHS[0]))["guidance.h"]
    assert "typedef struct { double k, eta, eps, alpha; } acvf_params;" in h_text
    assert "typedef struct { double e, chi_t, chi_t_dot, chi_d, chi_tilde, chi_c; } acvf_terms;" in h_text
    signature = "void acvf_guidance(double x, double y, double chi, double v_g, const acvf_params *p, acvf_terms *out)"
    assert signature + ";" in h_text and signature in c_text
    # No allocation and no file-scope state: the only top-level definition is the function.
    assert not re.search(r"\b(malloc|calloc|realloc|free|static)\b", c_text)
    body = c_text[c_text.index(signature) :]
    top_level = [line for line in c_text[: c_text.index(signature)].splitlines() if line and not line.startswith(("/*", " *", "#"))]
    assert top_level == [] and body.rstrip().endswith("}")
    assert not re.search(r"\bM_[A-Z0-9_]+\b", c_text)  # POSIX macros are not C99


@pytest.mark.skipif(COMPILER is None, reason="no C compiler (gcc or cc) on PATH")
@pytest.mark.parametrize(
    "text",
    [
        "abs(x) + 0.1*x",
        "2**(0.01*x) + pi*E*sqrt(2)*log(10)",
        "abs(log(1 + 0.01*x**2))",
        "asin(0.005*x) + acos(0.005*x) + sinh(0.01*x) + cosh(0.01*x) + tan(0.004*x)",
    ],
)
def test_every_function_compiles_strictly(text: str, tmp_path: Path) -> None:
    """Every function of the path language prints as strict C99 (a regression: log(2) printed as M_LN2)."""
    program = derivation(text).program
    lib = _compile(program, tmp_path)
    out, params = _Terms(), _Params(k=0.12, eta=1.0, eps=1.0, alpha=1.0)
    lib.acvf_guidance(30.0, -2.0, 0.4, 9.0, ctypes.byref(params), ctypes.byref(out))
    want = load_program(program, backend="math")(30.0, -2.0, 0.4, 9.0, k=0.12, eta=1.0, eps=1.0, alpha=1.0)
    for name in REQUIRED_OUTPUTS:
        assert abs(getattr(out, name) - want[name]) <= 1e-12 * (1 + abs(want[name])), name


# --------------------------------------------------------------------------- CasADi


@pytest.mark.parametrize("text", PATHS)
def test_casadi_function_equals_python(text: str) -> None:
    program = derivation(text).program
    function = casadi_function(program)
    assert function.name_out() == list(program.outputs)
    gains = {"k": 0.2, "eta": 1.3, "eps": 0.7, "alpha": 1.9}
    xs, ys, chis, speeds = _random_states(text, 60, seed=7 + len(text))
    want = load_program(program)(xs, ys, chis, speeds, **gains)
    for i in range(len(xs)):
        got = function(xs[i], ys[i], chis[i], speeds[i], *(gains[name] for name in program.param_names))
        for name, value in zip(program.outputs, got, strict=True):
            expected = float(np.broadcast_to(want[name], xs.shape)[i])
            assert abs(float(value) - expected) <= 1e-12 * (1 + abs(expected)), (name, i, float(value), expected)


# --------------------------------------------------------------------------- standalone and deterministic

BLOCKER = """
import importlib.abc, importlib.util, json, sys
BLOCKED = set(sys.argv[3].split(","))
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{name} is blocked in this test")
        return None
sys.meta_path.insert(0, Block())
for name in BLOCKED:
    try:
        __import__(name)
    except ImportError:
        pass
    else:
        raise SystemExit(f"could import {name}")
spec = importlib.util.spec_from_file_location("guidance_under_test", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
state = json.loads(sys.argv[2])
if sys.argv[4] == "numpy":
    import numpy
    out = module.guidance(numpy.array(state["x"]), numpy.array(state["y"]), state["chi"], state["v_g"], **module.PARAMETERS)
    out = {key: numpy.broadcast_to(value, numpy.shape(state["x"])).tolist() for key, value in out.items()}
else:
    out = {key: [module.guidance(x, y, state["chi"], state["v_g"], **module.PARAMETERS)[key] for x, y in zip(state["x"], state["y"])]
           for key in module.OUTPUTS}
assert not (BLOCKED & {m.split(".")[0] for m in sys.modules}), "a blocked module was imported"
print(json.dumps(out))
"""


@pytest.mark.parametrize("module", ["numpy", "math"])
def test_generated_python_runs_with_sympy_and_casadi_blocked(module: str, tmp_path: Path) -> None:
    text = PAPER_PATHS[2]
    program = derivation(text).program
    source = generated_folder(derivation(text))["guidance.py"] if module == "numpy" else numpy_source(program, module="math")
    (tmp_path / "guidance.py").write_text(source)
    (tmp_path / "blocker.py").write_text(BLOCKER)
    xs = [-100.0, 0.0, 12.5, 80.0]
    ys = [path_value(text, x) - e for x, e in zip(xs, [-20.0, 0.0, 1e4, 3.0], strict=True)]
    state = {"x": xs, "y": ys, "chi": 1.2, "v_g": 9.0}
    blocked = "sympy,casadi,acvf_design,mpmath" + (",numpy" if module == "math" else "")
    run = subprocess.run(
        [sys.executable, "-I", str(tmp_path / "blocker.py"), str(tmp_path / "guidance.py"), json.dumps(state), blocked, module],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    got = json.loads(run.stdout)
    want = load_program(program)(np.array(xs), np.array(ys), 1.2, 9.0, **program.defaults())
    assert set(got) == set(program.outputs)
    for name in program.outputs:
        assert np.allclose(got[name], np.broadcast_to(want[name], (4,)), rtol=1e-13, atol=1e-13), name


#: Prints every generated text of a few paths as one JSON object (run under different hash seeds).
GENERATE = """
import json
from acvf_design.codegen.python import numpy_source
from acvf_design.codegen.c_kernel import batch_source, program_source
from acvf_design.laws.derive import derive
from acvf_design.laws.generate import generated_folder
from acvf_design.sim.closed_loop import closed_loop_program

out = {}
for text in ("0.0005*x**3 - 0.05*x**2 + 0.5*x", "implicit: x**2/6400 + y**2/1600 - 1",
             "parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]"):
    derivation = derive(text)
    for name, body in generated_folder(derivation).items():
        out[f"{text} | {name}"] = body
    out[f"{text} | math module"] = numpy_source(derivation.program, module="math")
    if not text.startswith("parametric"):  # the batch kernel flies stateless error maps only
        out[f"{text} | batch kernel"] = batch_source(closed_loop_program(derivation).program)
out["nelson | guidance.c"] = generated_folder(derive("10*sin(0.05*x)", "nelson"))["guidance.c"]
out["analysis kernel"] = program_source(derive("10*sin(0.05*x)").analysis)
print(json.dumps(out))
"""


def test_generation_is_byte_identical_across_processes(tmp_path: Path) -> None:
    """Generated text does not depend on set or dict order: a fresh process under another hash seed prints the same bytes.

    The other process starts from an empty cache folder (everything generated there under its own seed); this one
    prints the same texts under its own hash seed (random unless ``PYTHONHASHSEED`` is set, and never the other's).
    """
    seed = "4242" if os.environ.get("PYTHONHASHSEED") != "4242" else "0"
    env = {**os.environ, "PYTHONHASHSEED": seed, "ACVF_CACHE_DIR": str(tmp_path / f"cache{seed}")}
    run = subprocess.run([sys.executable, "-c", GENERATE], capture_output=True, env=env, timeout=300, cwd=tmp_path)
    assert run.returncode == 0, run.stderr.decode()
    here = io.StringIO()
    with contextlib.redirect_stdout(here):
        exec(compile(GENERATE, "GENERATE", "exec"), {})
    first, second = json.loads(here.getvalue()), json.loads(run.stdout)
    assert len(first) == 34 and all(first.values())  # 9 files per path now (the folder that builds)
    differ = [name for name in first if first[name] != second.get(name)]
    assert differ == [] and here.getvalue().encode() == run.stdout, differ
