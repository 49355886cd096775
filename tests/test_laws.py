"""Every guidance law: sign of convergence on both sides, on-path invariants, reference points, C code, sources."""

import ctypes
import math
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError
from acvf_design.laws import REQUIRED_OUTPUTS, SlidingModeLaw, get_law, law_names
from acvf_design.laws.derive import derive
from acvf_design.laws.generate import generated_folder
from acvf_design.sim.model import Model, ground_speed
from acvf_design.sim.simulate import simulate

ALL_LAWS = law_names()
BASELINES = ["nelson", "arcsine", "l1", "npfg", "gvf", "lqr", "carrot"]
SINE = "10*sin(0.05*x)"
CUBIC = "0.0005*x**3 - 0.05*x**2 + 0.5*x"
LINE = "0.5*x + 3"
MODEL = Model.from_degrees(10.0, 5.0, 30.0)


def test_every_baseline_is_registered_and_every_parameter_has_a_source():
    assert set(["proposed", "proposed-sign", *BASELINES]) <= set(ALL_LAWS)
    for name in ALL_LAWS:
        law = get_law(name)
        assert law.title and law.citation
        for p in law.params:
            assert p.description.strip() and p.source.strip(), (name, p.name)
            p.check(p.default)


def _guidance(path, law, scalar=True):
    derivation = derive(path, law)
    return derivation, load_program(derivation.program, backend="math" if scalar else "numpy")


def _f(derivation):
    """f(x) of the explicit path (float for a float, array for an array), from the path's own evaluator."""

    def f(x):
        value = derivation.spec.evaluate(x)["f"]
        return float(value) if np.ndim(value) == 0 else value

    return f


def _slope(derivation):
    return lambda x: float(derivation.spec.evaluate(x)["df"])


def _params(derivation, wind=MODEL.wind):
    params = derivation.program.defaults()
    if "w_x" in params:
        params["w_x"], params["w_y"] = wind
    return params


@pytest.mark.parametrize("law", ALL_LAWS)
@pytest.mark.parametrize("path", [LINE, SINE])
def test_aligned_with_the_tangent_every_law_turns_toward_the_path(law, path):
    derivation, fn = _guidance(path, law)
    f, slope = _f(derivation), _slope(derivation)
    params = _params(derivation)
    for x0 in (-60.0, 0.0, 35.0):
        chi = math.atan(slope(x0))
        v_g = float(ground_speed(chi, MODEL.airspeed, *MODEL.wind))
        for side in (+1.0, -1.0):
            # e = f(x) - y = side * 4 m: side +1 puts the path 4 m to the LEFT of travel (turn left, omega > 0).
            out = fn(x0, f(x0) - side * 4.0, chi, v_g, **params)
            assert out["e"] == pytest.approx(side * 4.0)
            on_path = fn(x0, f(x0), chi, v_g, **params)
            assert side * (out["chi_c"] - on_path["chi_c"]) > 0, (x0, side)
            if path == LINE:
                assert side * (out["chi_c"] - chi) > 0


@pytest.mark.parametrize("law", ALL_LAWS)
def test_every_law_converges_from_both_sides_of_a_line_in_wind(law):
    derivation = derive(LINE, law)
    for side in (+1.0, -1.0):
        x0 = -50.0
        result = simulate(derivation, start=(x0, 0.5 * x0 + 3.0 - side * 20.0, math.atan(0.5)), model=MODEL, duration=20.0, dt=2e-3)
        m = result.metrics
        assert m.settled, (law, side)  # within ±0.2 m for good before 20 s
        # The error decreases from the start (no initial move away from the path).
        assert abs(result.history["e"][200]) < abs(result.history["e"][0])


@pytest.mark.parametrize("law", ["proposed", "proposed-sign", "nelson", "arcsine", "npfg", "gvf", "lqr"])
@pytest.mark.parametrize("path", [SINE, CUBIC])
def test_on_the_path_and_aligned_the_turn_rate_is_the_path_curvature_rate(law, path):
    """On the path with χ = χ_t the commanded rate must be exactly the tangent's rate χ̇_t (feed-forward)."""
    derivation, fn = _guidance(path, law)
    f, slope = _f(derivation), _slope(derivation)
    params = _params(derivation)
    for x0 in (-70.0, -20.0, 10.0, 45.0):
        chi = math.atan(slope(x0))
        v_g = float(ground_speed(chi, MODEL.airspeed, *MODEL.wind))
        out = fn(x0, f(x0), chi, v_g, **params)
        assert out["chi_c"] - chi == pytest.approx(out["chi_t_dot"], abs=1e-9)
        assert abs(out["chi_t_dot"]) > 0 or x0 == 0.0


def _brute_closest(f, x, y, half_width=80.0):
    """Global minimum of the distance by a dense grid, polished by a bounded scalar minimisation."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(x - half_width, x + half_width, 160001)
    d2 = (grid - x) ** 2 + (f(grid) - y) ** 2
    i = int(np.argmin(d2))
    step = grid[1] - grid[0]
    best = minimize_scalar(
        lambda u: (u - x) ** 2 + (f(u) - y) ** 2, bounds=(grid[i] - step, grid[i] + step), method="bounded", options={"xatol": 1e-12}
    )
    return float(best.x), math.sqrt(best.fun)


@pytest.mark.parametrize("path", [SINE, CUBIC, "0.008*x**2"])
def test_closest_point_projection_is_converged(path):
    derivation, fn = _guidance(path, "l1")
    f_np = f = _f(derivation)
    params = _params(derivation)
    rng = np.random.default_rng(7)
    for _ in range(12):
        x0 = float(rng.uniform(-90.0, 90.0))
        y0 = f(x0) + float(rng.uniform(-30.0, 30.0))
        out = fn(x0, y0, 0.3, 11.0, **params)
        xc, dist = _brute_closest(f_np, x0, y0)
        assert abs(out["cp_residual"]) < 1e-8
        assert abs(abs(out["cp_distance"]) - dist) < 1e-6
        assert abs(out["cp_xc"] - xc) < 1e-6
        assert math.copysign(1.0, out["cp_distance"]) == math.copysign(1.0, out["e"])


def test_l1_reference_point_is_on_the_path_at_distance_l1():
    derivation, fn = _guidance(SINE, "l1")
    f = _f(derivation)
    params = _params(derivation)
    for x0, offset, v_g in [(-50.0, 3.0, 12.0), (10.0, -8.0, 9.0), (60.0, 15.0, 14.0)]:
        y0 = f(x0) - offset
        out = fn(x0, y0, 0.2, v_g, **params)
        assert out["l1_distance"] == pytest.approx(0.75 * 17.0 * v_g / math.pi)
        assert abs(out["cp_distance"]) < out["l1_distance"]
        xr = out["ref_xr"]
        assert math.hypot(xr - x0, f(xr) - y0) == pytest.approx(out["l1_distance"], abs=1e-8)
        assert xr > out["cp_xc"]


def test_carrot_is_delta_ahead_along_the_path():
    derivation, fn = _guidance(CUBIC, "carrot")
    slope = _slope(derivation)
    params = _params(derivation)
    for x0, y0 in [(-40.0, -80.0), (0.0, 5.0), (70.0, 10.0)]:
        out = fn(x0, y0, 0.0, 10.0, **params)
        arc, _ = quad(lambda u: math.sqrt(1.0 + slope(u) ** 2), out["cp_xc"], out["carrot_xt"], epsabs=1e-12)
        assert arc == pytest.approx(params["delta"], rel=1e-5)  # to the 5-point Gauss-Legendre error of the law


@pytest.mark.parametrize("law", ["proposed", "nelson", "arcsine"])
def test_sliding_mode_profiles_slope_is_the_derivative_of_the_offset(law):
    obj = get_law(law)
    assert isinstance(obj, SlidingModeLaw)
    e = sp.Symbol("e", real=True)
    delta, slope = obj.profile(e)
    values = {p.symbol: p.default for p in obj.params}
    for value in (-150.0, -7.3, -0.01, 0.02, 3.0, 40.0):
        exact = float(sp.diff(delta, e).subs(values).subs(e, value).evalf(30))
        assert float(slope.subs(values).subs(e, value)) == pytest.approx(exact, rel=1e-12)
        assert abs(float(delta.subs(values).subs(e, value))) < math.pi / 2
        assert math.copysign(1.0, float(delta.subs(values).subs(e, value))) == math.copysign(1.0, value)
    assert float(slope.subs(values).subs(e, 0)) == pytest.approx(values[obj.param_symbol("k")])  # slope k at the path


def test_arcsine_is_a_labelled_reconstruction_that_differs_from_the_proposed_field():
    arcsine, proposed = get_law("arcsine"), get_law("proposed")
    assert arcsine.reconstruction and not proposed.reconstruction
    e = sp.Symbol("e", real=True)
    d_a, s_a = arcsine.profile(e)
    d_p, s_p = proposed.profile(e)
    k = {arcsine.param_symbol("k"): 0.12, proposed.param_symbol("k"): 0.12}
    assert float(s_a.subs(k).subs(e, 0)) == pytest.approx(float(s_p.subs(k).subs(e, 0)))  # same slope at the path
    assert abs(float((d_a - d_p).subs(k).subs(e, 10.0))) > 0.05  # a different field
    derivation = derive(SINE, "arcsine")
    assert "Reconstruction" in derivation.markdown()
    files = generated_folder(derivation)
    assert "RECONSTRUCTION" in files["guidance.c"] and "RECONSTRUCTION" in files["guidance.py"]


def test_nelson_field_is_the_published_atan_field():
    derivation, fn = _guidance(LINE, "nelson")
    params = _params(derivation)
    chi_t = math.atan(0.5)
    for e in (-30.0, -1.0, 0.5, 12.0):
        out = fn(0.0, 3.0 - e, chi_t, 10.0, **params)
        assert out["chi_d"] == pytest.approx(chi_t + params["chi_inf"] * 2 / math.pi * math.atan(params["k"] * e))


def test_lqr_defaults_are_python_control_lqr_gains():
    from acvf_design.laws.lqr import KCHI, KD, design_gains

    gains = design_gains()
    assert gains["k_d"] == pytest.approx(KD.default, rel=1e-9)
    assert gains["k_chi"] == pytest.approx(KCHI.default, rel=1e-9)
    # Closed loop of the linearised error dynamics: s^2 + k_chi s + V k_d, here omega_n = 1, zeta = sqrt(3)/2.
    poles = np.roots([1.0, gains["k_chi"], 10.0 * gains["k_d"]])
    assert np.all(poles.real < 0)
    assert np.abs(poles) == pytest.approx([1.0, 1.0])
    with pytest.raises(ParameterError):
        design_gains(r=0.0)


def test_look_ahead_laws_need_an_explicit_path_and_gvf_takes_an_implicit_one():
    circle = "implicit: x**2 + y**2 - 2500"
    for law in ("l1", "npfg", "carrot"):
        with pytest.raises(ParameterError, match="explicit path"):
            derive(circle, law)
    for law in ("gvf", "lqr"):
        derivation = derive(circle, law)
        fn = load_program(derivation.program, backend="math")
        params = _params(derivation)
        # On the circle's tangent at (R + 5, 0), counter-clockwise (chi = 90 deg): the path is to the left.
        outside = fn(55.0, 0.0, math.pi / 2, 10.0, **params)
        inside = fn(45.0, 0.0, math.pi / 2, 10.0, **params)
        assert outside["chi_c"] - math.pi / 2 > inside["chi_c"] - math.pi / 2
        assert outside["e"] > 0 > inside["e"]


def _compile(tmp_path, name, files):
    folder = tmp_path / name
    folder.mkdir()
    for file, text in files.items():
        (folder / file).write_text(text)
    lib = folder / "libguidance.so"
    cmd = [
        "gcc",
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-O1",
        "-shared",
        "-fPIC",
        str(folder / "guidance.c"),
        "-o",
        str(lib),
        "-lm",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return ctypes.CDLL(str(lib))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler (gcc) on this machine")
@pytest.mark.parametrize("law", ALL_LAWS)
def test_generated_c_compiles_cleanly_and_matches_python(law, tmp_path):
    derivation = derive(SINE, law)
    lib = _compile(tmp_path, law, generated_folder(derivation))
    params = _params(derivation)
    names = list(derivation.program.param_names)

    class Params(ctypes.Structure):
        _fields_ = [(n, ctypes.c_double) for n in names]

    class Terms(ctypes.Structure):
        _fields_ = [(n, ctypes.c_double) for n in REQUIRED_OUTPUTS]

    fn = lib.acvf_guidance
    fn.argtypes = [ctypes.c_double] * 4 + [ctypes.POINTER(Params), ctypes.POINTER(Terms)]
    fn.restype = None
    python = load_program(derivation.program, backend="math")
    p = Params(*[params[n] for n in names])
    for state in [(-100.0, -20.0, math.pi / 2, 11.3), (0.0, 0.0, 0.0, 14.3), (37.0, 12.0, -2.5, 7.1)]:
        out = Terms()
        fn(*state, ctypes.byref(p), ctypes.byref(out))
        expected = python(*state, **params)
        for key in REQUIRED_OUTPUTS:
            assert getattr(out, key) == pytest.approx(expected[key], rel=1e-9, abs=1e-12), key


def test_closest_point_is_global_30_to_45_m_off_the_sinusoid():
    """The scan-seeded projection finds the global closest point where Newton from X = x alone does not."""
    from acvf_design.geometry import geometry
    from acvf_design.laws.closest import closest_point
    from acvf_design.program import Program

    derivation, fn = _guidance(SINE, "npfg", scalar=False)
    f = _f(derivation)
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-150.0, 150.0, 400)
    y0 = f(x0) + rng.uniform(30.0, 45.0, 400) * rng.choice([-1.0, 1.0], 400)
    out = fn(x0, y0, np.zeros(400), np.full(400, 10.0), **_params(derivation))
    grid = np.linspace(-260.0, 260.0, 52001)
    best = np.sqrt(np.min((grid[None, :] - x0[:, None]) ** 2 + (f(grid)[None, :] - y0[:, None]) ** 2, axis=1))
    found = np.max(np.abs(np.abs(out["npfg_track_error"]) - best))
    assert found < 2e-3  # the grid's own resolution
    # Newton alone from X = x (scan = 1, the former projection) misses some of these states
    geo = geometry(derivation.spec)
    proj = closest_point(geo, scan=1, prefix="nw")
    newton = load_program(
        Program("newton_only", geo.inputs, (), tuple(geo.steps()) + proj.steps, ("nw_distance",)), backend="numpy"
    )
    missed = np.abs(np.abs(newton(x0, y0, np.zeros(400), np.full(400, 10.0))["nw_distance"]) - best)
    assert np.max(missed) > 10 * max(found, 1e-3)


def test_l1_sums_nu1_and_nu2_unwrapped_as_ardupilot():
    """Where ν1 + ν2 passes ±π, ArduPilot clips the unwrapped sum (turning one way) where a wrapped error turns the other."""
    derivation, fn = _guidance("0.0*x", "l1")
    params = _params(derivation)
    v_g = 10.0
    l1 = 0.75 * 17.0 * v_g / math.pi
    for y0, chi in ((-10.0, math.radians(-170.0)), (10.0, math.radians(170.0)), (-10.0, math.radians(100.0)), (5.0, 0.2)):
        out = fn(0.0, y0, chi, v_g, **params)
        nu1 = math.asin(max(-0.7071, min(0.7071, -y0 / l1)))  # the path is on the left (> 0) when y0 < 0
        nu2 = math.atan2(math.sin(-chi), math.cos(-chi))  # from the velocity to the track (course 0)
        nu = max(-math.pi / 2, min(math.pi / 2, nu1 + nu2))
        assert out["eta_l1"] == pytest.approx(nu, abs=1e-12)
        assert out["a_cmd"] == pytest.approx(4 * 0.75**2 * v_g**2 / l1 * math.sin(nu), rel=1e-12)
    # the first two states are the ~148 deg cases: ArduPilot turns away from the wrapped error's sense
    out = fn(0.0, -10.0, math.radians(-170.0), v_g, **params)
    wrapped = math.atan2(math.sin(math.asin(10.0 / l1) + math.radians(170.0)), math.cos(math.asin(10.0 / l1) + math.radians(170.0)))
    assert out["a_cmd"] > 0 > wrapped


@pytest.mark.parametrize("law", ["l1", "npfg", "gvf"])
def test_bank_commanding_laws_are_flown_as_the_coordinated_turn(law):
    """L1, NPFG and GVF command a bank atan(a_cmd/g): the model flies a_cmd cos(χ − ψ)/v_g with the true wind."""
    from acvf_design.sim.loop import ClosedLoop
    from acvf_design.sim.model import crab_cosine

    derivation = derive(SINE, law)
    loop = ClosedLoop(derivation, MODEL, {}, scalar=True)
    for x0, y0, chi in ((-60.0, -20.0, 1.2), (10.0, 25.0, -0.4), (40.0, 3.0, 2.5)):
        (_, _, chi_dot, _), terms = loop.rhs(x0, y0, chi)
        cos_crab = crab_cosine(chi, MODEL.airspeed, *MODEL.wind)
        assert chi_dot == pytest.approx(terms["a_cmd"] * cos_crab / terms["v_g"], rel=1e-12)
        assert terms["phi"] == pytest.approx(math.atan(terms["a_cmd"] / 9.80665), rel=1e-12)
        if law == "npfg":  # NPFG's own prediction (its wind estimate is the true wind) is what is flown
            assert chi_dot == pytest.approx(terms["chi_c"] - chi, rel=1e-9)


def test_l1_is_labelled_park_with_ardupilot_gains():
    assert get_law("l1").title.startswith("L1 (Park et al.; ArduPilot gains)")
