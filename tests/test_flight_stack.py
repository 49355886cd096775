"""The code a flight stack drops in: path families, the NED frame, the commands, the status word, the folder.

The references are the toolkit's own programs (a fixed path against the family at the same values, the
x/y code against the NED code under the frame map) and, for the compiled code, the 30-digit vectors the
folder ships with.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from acvf_design.codegen.flight import GRAVITY, FlightOptions, flight_program
from acvf_design.codegen.load import load_program
from acvf_design.codegen.python import load_source, numpy_source
from acvf_design.commands.derive import _family
from acvf_design.errors import ParameterError, PathSyntaxError
from acvf_design.laws.derive import derive
from acvf_design.laws.generate import generated_folder
from acvf_design.paths import parse_path
from acvf_design.paths.language import MAX_DEGREE, parse_expression

COMPILER = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow", "-Wdouble-promotion"]
OUTPUTS = ("e", "chi_t", "chi_d", "chi_tilde", "chi_c", "omega", "a_u", "phi_c")


def _states(n: int, seed: int, f) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-150, 150, n)
    y = f(x) - rng.normal(0, 40, n)
    chi = rng.uniform(-math.pi, math.pi, n)
    v_a = rng.uniform(12, 20, n)
    wx, wy = rng.uniform(-5, 5, n), rng.uniform(-5, 5, n)
    cross = wx * np.sin(chi) - wy * np.cos(chi)
    v_g = wx * np.cos(chi) + wy * np.sin(chi) + np.sqrt(v_a**2 - cross**2)
    return x, y, chi, v_g, v_a, wx, wy


def _command(text: str, options: FlightOptions | None = None, **family: float):
    derivation = derive(text, path_params=family or None)
    flight = flight_program(derivation.program, options or FlightOptions())
    module = load_source(numpy_source(derivation.program, flight=flight), label="flight_test")
    return module.command, derivation


@pytest.mark.parametrize(("A", "w"), [(10.0, 0.05), (20.0, 0.02)])
def test_a_family_generated_once_equals_the_fixed_paths(A: float, w: float) -> None:
    family, derivation = _command("A*sin(w*x)", A=10.0, w=0.05)
    fixed, _ = _command(f"{A!r}*sin({w!r}*x)")
    assert derivation.program.param_names[-2:] == ("A", "w")
    states = _states(200, seed=int(A), f=lambda x: A * np.sin(w * x))
    got, want = family(*states, A=A, w=w), fixed(*states)
    for name in OUTPUTS:
        np.testing.assert_allclose(got[name], want[name], rtol=1e-12, atol=1e-12, err_msg=name)
    # and the toolkit-frame program (what the simulator flies) takes the family as parameters too
    core = load_program(derivation.program)(*states[:4], **{**derivation.program.defaults(), "A": A, "w": w})
    np.testing.assert_allclose(core["chi_c"], load_program(fixed_program := derive(f"{A!r}*sin({w!r}*x)").program)(*states[:4], **fixed_program.defaults())["chi_c"], rtol=1e-12, atol=1e-12)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.arctan2(np.sin(a), np.cos(a))


@pytest.mark.parametrize("text", ["0.008*x**2", "10*sin(0.05*x)"])
def test_ned_outputs_equal_xy_outputs_under_the_frame_map(text: str) -> None:
    xy, derivation = _command(text, FlightOptions(bank_limit_deg=30))
    ned, _ = _command(text, FlightOptions(frame="ned", bank_limit_deg=30))
    f = derivation.spec.evaluate
    x, y, chi, v_g, v_a, wx, wy = _states(300, seed=3, f=lambda s: f(s)["f"])
    a = xy(x, y, chi, v_g, v_a, wx, wy)
    # north = y, east = x, course = pi/2 - chi, wind (north, east) = (w_y, w_x)
    b = ned(y, x, _wrap(math.pi / 2 - chi), v_g, v_a, wy, wx)
    np.testing.assert_allclose(b["e"], a["e"], rtol=1e-12, atol=1e-12)
    for name in ("chi_t", "chi_d", "chi_c"):
        np.testing.assert_allclose(_wrap(b[name] - (math.pi / 2 - a[name])), 0.0, atol=1e-12, err_msg=name)
    for name in ("chi_tilde", "omega", "a_u", "phi_c"):  # turn-rate-like: clockwise positive in NED
        np.testing.assert_allclose(b[name], -a[name], rtol=1e-12, atol=1e-12, err_msg=name)
    np.testing.assert_array_equal(b["bank_limited"], a["bank_limited"])
    np.testing.assert_array_equal(b["status"], a["status"])
    assert np.any(a["bank_limited"] > 0.5) and np.any(a["bank_limited"] < 0.5)


def test_commands_bank_and_wrap() -> None:
    command, _ = _command("0.008*x**2", FlightOptions(bank_limit_deg=20))
    # the case of a chi_c outside (-pi, pi]: (300, -5, chi = -3.0)
    out = command(300.0, -5.0, -3.0, 12.0, 15.0, 3.0, -2.0)
    assert -math.pi < float(out["chi_c"]) <= math.pi
    assert math.isclose(float(out["a_u"]), 12.0 * float(out["omega"]), rel_tol=1e-15)
    raw_crab = math.atan(float(out["a_u"]) / GRAVITY)
    cross = 3.0 * math.sin(-3.0) + 2.0 * math.cos(-3.0)
    crab = math.atan(float(out["a_u"]) / (GRAVITY * math.sqrt(15.0**2 - cross**2) / 15.0))
    assert abs(crab) > abs(raw_crab)  # the crab cosine makes the bank steeper
    assert float(out["phi_c"]) == pytest.approx(math.copysign(math.radians(20), crab))
    assert float(out["bank_limited"]) == 1.0 and int(out["status"]) & 16
    free = command(300.0, -5.0, -3.0, 12.0, 0.0, 3.0, -2.0)  # v_a = 0: no crab term
    assert float(free["phi_c"]) == pytest.approx(math.copysign(math.radians(20), raw_crab))


def test_bad_input_sets_the_status_never_a_silent_nan() -> None:
    command, _ = _command("0.008*x**2")
    out = command(np.array([1.0, math.nan, 5.0]), 0.0, np.array([0.3, 0.3, math.inf]), 12.0, 15.0, 0.0, 0.0)
    assert [int(s) & 1 for s in out["status"]] == [0, 1, 1] and out["status"][0] == 0
    for name in ("omega", "a_u", "phi_c"):
        assert np.all(np.isfinite(out[name])) and out[name][1] == 0.0 and out[name][2] == 0.0
    assert out["chi_c"][1] == pytest.approx(0.3)
    windy = command(10.0, 0.0, 0.0, 12.0, 5.0, 0.0, 8.0)  # crosswind 8 m/s at v_a 5 m/s
    assert int(windy["status"]) == 32 and math.isfinite(float(windy["phi_c"]))


def test_path_parameters_are_declared_names_only() -> None:
    assert _family(["A=10", "w=0.05"]) == {"A": 10.0, "w": 0.05}
    with pytest.raises(PathSyntaxError, match="unknown name 'B'"):
        parse_path("A*sin(B*x)", path_params={"A": 1.0})
    for bad in ({"x": 1.0}, {"sin": 1.0}, {"double": 1.0}, {"A": math.nan}, {"1A": 1.0}):
        with pytest.raises(ParameterError):
            parse_path("x", path_params=bad)
    with pytest.raises(ParameterError, match="do not appear"):
        parse_path("A*x", path_params={"A": 1.0, "q": 2.0})
    with pytest.raises(ParameterError, match="parameters of law"):
        derive("k*x", path_params={"k": 1.0})
    with pytest.raises(ParameterError, match="explicit paths"):
        parse_path("implicit: x**2 + y**2 - R", path_params={"R": 100.0})
    with pytest.raises(ParameterError):
        _family(["A"])
    assert "defaults" in parse_path("A*x", path_params={"A": 2.0}).describe()


@pytest.mark.parametrize("text", ["((sin(x)**100)**100)**100", "(x**20)**20", "x**100*x**100*x", "(exp(x)**50)**5"])
def test_nested_exponents_are_capped_by_total_degree(text: str) -> None:
    with pytest.raises(PathSyntaxError, match=f"degree larger than {MAX_DEGREE}"):
        parse_expression(text)


def test_long_sums_and_products_are_one_level_of_nesting() -> None:
    expr = parse_expression("+".join(f"{i + 1}*x" for i in range(140)))  # 140 terms, once refused as too deep
    assert expr.free_symbols == {parse_expression("x").free_symbols.pop()}
    assert parse_expression("*".join(["(1+x/9)"] * 90)) is not None
    with pytest.raises(PathSyntaxError, match="nested deeper"):
        parse_expression("sin(" * 70 + "x" + ")" * 70)


# --------------------------------------------------------------------------- the folder, compiled


def _write(folder: Path, files: dict[str, str]) -> None:
    folder.mkdir(parents=True)
    for name, text in files.items():
        (folder / name).write_text(text)


@pytest.mark.skipif(COMPILER is None, reason="no C compiler on PATH")
def test_the_folder_builds_and_passes_with_the_readme_command(tmp_path: Path) -> None:
    files = generated_folder(derive("10*sin(0.05*x)"), FlightOptions(bank_limit_deg=30), n_vectors=120)
    _write(tmp_path / "out", files)
    readme = files["README.md"]
    command = readme.split("```sh\n", 1)[1].split("\n```", 1)[0].strip()
    run = subprocess.run(command, shell=True, cwd=tmp_path / "out", capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr + run.stdout
    assert "120 rows, 0 failed" in run.stdout and "state 0:" in run.stdout


MAIN = """
#include <stdio.h>
#include "a/{ha}"
#include "b/{hb}"
int runner_a(int argc, char **argv);
int runner_b(int argc, char **argv);
int main(void)
{{
    char *va[] = {{"a", "a/test_vectors.csv", NULL}};
    char *vb[] = {{"b", "b/test_vectors.csv", NULL}};
    const para_params pa = PARA_PARAMS_DEFAULT;
    const ell_params pb = ELL_PARAMS_DEFAULT;
    para_command_out oa;
    ell_command_out ob;
    const float w = ell_init_w(10.0f, 70.0f);
    const unsigned sa = para_command(30.0f, 2.0f, 0.4f, 14.0f, 15.0f, 1.0f, 2.0f, &pa, &oa);
    const unsigned sb = ell_command(10.0f, 70.0f, 0.4f, 14.0f, w, 15.0f, 1.0f, 2.0f, &pb, &ob);
    printf("%u %u %g %g\\n", sa, sb, (double)oa.phi_c, (double)ob.w_star);
    return runner_a(2, va) | runner_b(2, vb);
}}
"""


@pytest.mark.slow
@pytest.mark.skipif(COMPILER is None, reason="no C compiler on PATH")
def test_two_paths_float_ned_link_into_one_program_and_pass_their_vectors(tmp_path: Path) -> None:
    a = generated_folder(derive("0.008*x**2"), FlightOptions(frame="ned", precision="float", prefix="para", bank_limit_deg=35), n_vectors=150)
    b_spec = "parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]"
    b = generated_folder(derive(b_spec), FlightOptions(frame="ned", precision="float", prefix="ell"), n_vectors=150)
    _write(tmp_path / "a", a)
    _write(tmp_path / "b", b)
    assert "#ifndef PARA_H" in a["para_guidance.h"] and "float ell_init_w(float north, float east);" in b["ell_guidance.h"]
    (tmp_path / "main.c").write_text(MAIN.format(ha="para_guidance.h", hb="ell_guidance.h"))
    sources = ["main.c", "a/para_guidance.c", "b/ell_guidance.c"]
    objects = []
    for folder, name in (("a", "runner_a"), ("b", "runner_b")):
        obj = f"{folder}_runner.o"
        run = subprocess.run([COMPILER, *STRICT, f"-Dmain={name}", "-c", f"{folder}/test_runner.c", "-o", obj], cwd=tmp_path, capture_output=True, text=True)
        assert run.returncode == 0 and not run.stderr, run.stderr
        objects.append(obj)
    run = subprocess.run([COMPILER, *STRICT, "-o", "both", *sources, *objects, "-lm"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0 and not run.stderr, run.stderr
    run = subprocess.run(["./both"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr + run.stdout
    assert run.stdout.count("150 rows, 0 failed") == 2


def test_casadi_command_equals_the_python_command() -> None:
    from acvf_design.codegen.casadi import casadi_command

    options = FlightOptions(frame="ned", bank_limit_deg=25)
    command, derivation = _command("A*sin(w*x)", options, A=10.0, w=0.05)
    flight = flight_program(derivation.program, options)
    function = casadi_command(flight)
    assert function.name_out()[-1] == "status" and function.name_in()[-3:] == ["A", "w", "bank_limit"]
    params = {**flight.defaults(), "A": 20.0, "w": 0.02}
    rows = [(40.0, 30.0, 0.3, 14.0, 15.0, 2.0, -1.0), (-20.0, 100.0, -2.9, 17.0, 18.0, 0.0, 4.0), (math.nan, 0.0, 0.1, 12.0, 15.0, 0.0, 0.0)]
    for row in rows:
        want = command(*row, **{k: params[k] for k in ("A", "w")})
        got = dict(zip(function.name_out(), (float(v) for v in function(*row, *params.values())), strict=True))
        for name in function.name_out():
            assert got[name] == pytest.approx(float(want[name]), abs=1e-12, nan_ok=True), (name, row)
        assert math.isfinite(got["omega"]) and math.isfinite(got["phi_c"])  # flagged, never a silent NaN


@pytest.mark.skipif(COMPILER is None, reason="no C compiler on PATH")
@pytest.mark.skipif(shutil.which("make") is None, reason="no make on PATH")
@pytest.mark.parametrize("scenario", ["table1", "parabola1", "polynomial1"])
def test_float_code_agrees_along_the_papers_scenarios(scenario: str, tmp_path: Path) -> None:
    """Float NED code against the 30-digit reference at states along the paper's runs (double xy runs too)."""
    from acvf_design.sim.scenarios import load_scenario
    from acvf_design.sim.simulate import simulate

    sc = load_scenario(scenario)
    run = simulate(sc.spec(), "proposed", start=sc.start, model=sc.model, duration=sc.duration, dt=0.01)
    h = run.history
    pick = np.linspace(0, len(h["t"]) - 1, 80).astype(int)
    wind = (sc.model.wind_speed * math.cos(sc.model.wind_direction), sc.model.wind_speed * math.sin(sc.model.wind_direction))
    states = np.column_stack(
        [h["x"][pick], h["y"][pick], _wrap(h["chi"][pick]), h["v_g"][pick], np.full(80, sc.model.airspeed), np.full(80, wind[0]), np.full(80, wind[1])]
    )
    derivation = derive(sc.spec())
    for precision, frame in (("float", "ned"), ("double", "xy")):
        folder = tmp_path / precision
        _write(folder, generated_folder(derivation, FlightOptions(frame=frame, precision=precision, bank_limit_deg=45), states=states))
        out = subprocess.run(["make", "-s", "check"], cwd=folder, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr + out.stdout
        assert "80 rows, 0 failed" in out.stdout
