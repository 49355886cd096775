"""Implicit curves: the identities of docs/curves.md §1, the path language, direction, invariances, closed loop."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_program
from acvf_design.commands.cli import main
from acvf_design.errors import ParameterError, PathSyntaxError
from acvf_design.geometry.level_set import CHI_T, GRAD, Geometry
from acvf_design.laws.derive import derive
from acvf_design.paths import ExplicitPath, ImplicitCurve, ParametricCurve, implicit_path, parse_direction, parse_path
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import simulate

CIRCLE = "implicit: x**2 + y**2 - 2500"
ELLIPSE = "implicit: x**2/6400 + y**2/1600 - 1"
SINE = "10*sin(0.05*x)"
TABLE1_START = (-100.0, -20.0, math.radians(90.0))
COMPARED = ("e", "chi_t", "chi_t_dot", "chi_tilde", "chi_c", "e_dot", "omega")


# --- §1 identities, symbolic, for a generic phi -------------------------------------------------------------

PHI = sp.Function("phi")(sym.x, sym.y)


def _generic(s: int, mode: str) -> Geometry:
    return Geometry(ImplicitCurve(text="generic", phi=PHI, direction=s, error_mode=mode))


def _closed_form(geom: Geometry) -> sp.Expr:
    """ė in closed form with sin/cos(chi_t) written from the gradient (what atan2 means)."""
    g = sp.sqrt(geom.phi_x**2 + geom.phi_y**2)
    closed = sp.expand_trig(geom.e_dot_closed(CHI_T, GRAD).subs(GRAD, g))
    return closed.subs({sp.sin(CHI_T): geom.s * geom.phi_x / g, sp.cos(CHI_T): -geom.s * geom.phi_y / g})


@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("mode", ["raw", "normalised"])
def test_error_rate_closed_form_equals_chain_rule_for_generic_phi(s, mode):
    geom = _generic(s, mode)
    assert sp.simplify(_closed_form(geom) - geom.e_dot_chain) == 0


@pytest.mark.parametrize("s", [1, -1])
def test_tangent_rate_closed_form_equals_chain_rule_and_does_not_depend_on_s(s):
    geom = _generic(s, "normalised")
    assert sp.simplify(geom.chi_t_dot - geom.chi_t_dot_chain) == 0
    assert sp.simplify(geom.chi_t_dot - _generic(-s, "raw").chi_t_dot) == 0


@pytest.mark.parametrize("s", [1, -1])
def test_tangent_is_unit_orthogonal_to_gradient_and_phi_negative_on_the_left(s):
    geom = _generic(s, "normalised")
    g = sp.sqrt(geom.phi_x**2 + geom.phi_y**2)
    tau = sp.Matrix([-s * geom.phi_y, s * geom.phi_x]) / g
    # chi_t = atan2(s phi_x, -s phi_y) is the angle of tau
    assert geom.chi_t == sp.atan2(s * geom.phi_x, -s * geom.phi_y)
    assert sp.simplify(tau.dot(sp.Matrix([geom.phi_x, geom.phi_y]))) == 0
    assert sp.simplify(tau.dot(tau) - 1) == 0
    # left normal of tau is -s grad phi/G: phi decreases to the left when s = +1
    left = sp.Matrix([-tau[1], tau[0]])
    assert sp.simplify(left - (-s) * sp.Matrix([geom.phi_x, geom.phi_y]) / g) == sp.zeros(2, 1)


def test_explicit_path_is_the_special_case_phi_f_minus_y():
    f = sp.Function("f")
    phi = f(sym.x) - sym.y
    geom = Geometry(ExplicitPath(text="f", f=f(sym.x)))
    assert geom.phi == phi
    fp, fpp = sp.diff(f(sym.x), sym.x), sp.diff(f(sym.x), sym.x, 2)
    assert sp.simplify(geom.chi_t_dot - fpp / (1 + fp**2) * sym.v_g * sp.cos(sym.chi)) == 0
    # eq. (6): e_dot = v_g sin(chi_t - chi)/cos chi_t, with |grad phi| = 1/cos chi_t = sqrt(1 + f'^2)
    assert sp.simplify(geom.grad_norm - sp.sqrt(1 + fp**2)) == 0
    assert sp.simplify(sp.tan(geom.chi_t) - fp) == 0


@pytest.mark.parametrize("mode", ["raw", "normalised"])
def test_proposition_1_generalised_on_the_manifold(mode):
    """On chi = chi_d: d/dt(phi²/2) = -|phi| G v_g (1 - exp(-k|e|)), sampled for the ellipse in both error modes."""
    der = derive(parse_path(ELLIPSE, "cw", error_mode=mode))
    fn = load_program(der.program)
    phi = sp.Matrix([der.geometry.phi, der.geometry.phi_x, der.geometry.phi_y])
    from acvf_design.codegen.load import load_function

    pf = load_function({"phi": phi[0], "px": phi[1], "py": phi[2]}, (sym.x, sym.y))
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-150, 150, 400), rng.uniform(-150, 150, 400)
    v = 12.0
    terms = fn(x, y, 0.0, v, **der.program.defaults())
    ok = np.asarray(terms["guard"]) < 0.5
    chi_d = np.asarray(terms["chi_d"])
    p = pf(x, y)
    dphi = p["px"] * v * np.cos(chi_d) + p["py"] * v * np.sin(chi_d)
    vdot = p["phi"] * dphi
    g = np.hypot(p["px"], p["py"])
    expected = -np.abs(p["phi"]) * g * v * (1 - np.exp(-0.12 * np.abs(np.asarray(terms["e"]))))
    assert np.allclose(vdot[ok], expected[ok], rtol=1e-9, atol=1e-12 * np.max(np.abs(vdot)))
    assert np.all(vdot[ok][np.abs(p["phi"][ok]) > 1e-9] < 0)


# --- path language ------------------------------------------------------------------------------------------


def test_curve_texts_parse_with_the_same_allow_list_and_columns_count_from_the_whole_text():
    spec = parse_path(ELLIPSE)
    assert isinstance(spec, ImplicitCurve) and spec.error_mode == "normalised"
    assert spec.phi == sym.x**2 / 6400 + sym.y**2 / 1600 - 1
    with pytest.raises(PathSyntaxError, match="unknown name 'z' at column 18"):
        parse_path("implicit: x**2 + z")
    with pytest.raises(PathSyntaxError, match="attribute access"):
        parse_path("implicit: x.__class__")
    with pytest.raises(PathSyntaxError, match="unknown name 'x' at column 13"):
        parse_path("parametric: x, sin(t); t in [0, 1]")
    with pytest.raises(PathSyntaxError, match="unknown name 't' at column 28"):
        parse_path("parametric: t, t; t in [0, t]")


def test_parametric_domain_bounds_are_constant_expressions():
    spec = parse_path("parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]")
    assert isinstance(spec, ParametricCurve) and spec.closed
    assert spec.domain == (0.0, 2 * math.pi)
    assert parse_path("parametric: t, t**2; t in [-sqrt(4), 3]").domain == (-2.0, 3.0)
    assert not parse_path("parametric: t, t**2; t in [-2, 3]").closed
    for bad, message in [
        ("parametric: cos(t), sin(t)", "one ';'"),
        ("parametric: cos(t); t in [0, 1]", "two coordinates"),
        ("parametric: cos(t), sin(t); s in [0, 1]", "t in \\[A, B\\]"),
        ("parametric: cos(t), sin(t); t in [1, 0]", "A < B"),
        ("parametric: 3, 4; t in [0, 1]", "depend on t"),
    ]:
        with pytest.raises(PathSyntaxError, match=message):
            parse_path(bad)


def test_explicit_paths_keep_working_and_take_no_other_direction():
    spec = parse_path(SINE)
    assert isinstance(spec, ExplicitPath) and spec.direction == 1 and spec.error_mode == "raw"
    assert parse_path("explicit: " + SINE).expr == spec.expr
    assert parse_path(SINE, direction="ccw").direction == 1
    with pytest.raises(ParameterError, match="flown toward \\+x"):
        parse_path(SINE, direction="cw")
    with pytest.raises(ParameterError, match="'ccw' or 'cw'"):
        parse_direction("clockwise")


@pytest.mark.parametrize(
    "text, direction, s, phrase",
    [
        (CIRCLE, "ccw", 1, "s=+1: counter-clockwise, phi<0 on the left, e>0 on the right"),
        (CIRCLE, "cw", -1, "s=-1: clockwise, phi>0 on the left, e>0 on the right"),
        ("implicit: 2500 - x**2 - y**2", "ccw", -1, "s=-1: counter-clockwise, phi>0 on the left"),
        ("implicit: 2500 - x**2 - y**2", "cw", 1, "s=+1: clockwise, phi<0 on the left"),
        ("implicit: 10*sin(0.05*x) - y", "ccw", 1, "open curve"),
    ],
)
def test_direction_is_decided_on_the_signed_area_of_the_traced_contour(text, direction, s, phrase):
    spec = parse_path(text, direction)
    assert spec.direction == s
    assert phrase in spec.describe()


def test_error_is_plus_delta_a_distance_delta_to_the_right():
    """CCW around the circle the outside is on the right; CW it is the inside."""
    for direction, sign in (("ccw", 1), ("cw", -1)):
        der = derive(parse_path(CIRCLE, direction))
        fn = load_program(der.program, backend="math")
        for delta in (0.01, 0.5, 3.0):
            out = fn(50.0 + sign * delta, 0.0, 0.0, 10.0, **der.program.defaults())
            assert out["e"] == pytest.approx(delta, rel=delta / 50)  # first-order distance: (r²-R²)/2r


# --- equalities and invariances -----------------------------------------------------------------------------


def _random_states(n: int, seed: int, lo: float = -150.0, hi: float = 150.0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return rng.uniform(lo, hi, n), rng.uniform(lo, hi, n), rng.uniform(-math.pi, math.pi, n), rng.uniform(5.0, 15.0, n)


def _terms(program, states) -> dict[str, np.ndarray]:
    out = load_program(program)(*states, **program.defaults())
    return {k: np.broadcast_to(np.asarray(v, dtype=float), states[0].shape) for k, v in out.items()}


def test_implicit_sine_with_raw_error_equals_the_explicit_path():
    explicit = derive(SINE).program
    implicit = derive(parse_path("implicit: 10*sin(0.05*x) - y", error_mode="raw")).program
    states = _random_states(500, 1)
    a, b = _terms(explicit, states), _terms(implicit, states)
    for key in COMPARED:
        assert np.allclose(a[key], b[key], rtol=0, atol=1e-9), key
    assert np.allclose(np.angle(np.exp(1j * (a["chi_d"] - b["chi_d"]))), 0.0, atol=1e-9)
    assert np.all(b["guard"] == 0.0)


def test_implicit_sine_with_raw_error_flies_table_1_exactly():
    model = Model.from_degrees(10, 5, 30)
    ref = simulate(SINE, "proposed", TABLE1_START, model, duration=15.0)
    imp = simulate(parse_path("implicit: 10*sin(0.05*x) - y", error_mode="raw"), "proposed", TABLE1_START, model, duration=15.0)
    assert imp.metrics.settling_time_s == pytest.approx(ref.metrics.settling_time_s, abs=1e-9)
    assert imp.metrics.control_effort == pytest.approx(ref.metrics.control_effort, rel=1e-9)
    for key in ("x", "y", "chi", "e"):
        assert np.max(np.abs(imp.history[key] - ref.history[key])) < 1e-9, key
    # and it is the paper's Table I row as this simulator reproduces it (4.24 s / 342.5 published)
    assert ref.metrics.settling_time_s == pytest.approx(4.2479, abs=1e-3)
    assert ref.metrics.control_effort == pytest.approx(342.749, rel=1e-4)


@pytest.mark.parametrize("scale", [7.5, 1e-3])
def test_normalised_law_does_not_change_when_phi_is_scaled(scale):
    phi = parse_path(ELLIPSE).phi
    base = derive(implicit_path(phi, "cw")).program
    scaled = derive(implicit_path(scale * phi, "cw")).program
    states = _states_with_guard_hits(400, 2, [(0.0, 0.0)])
    _assert_same_law(_terms(base, states), _terms(scaled, states), 1e-9)


def _assert_same_law(a: dict[str, np.ndarray], b: dict[str, np.ndarray], tol: float) -> None:
    """Equal to ``tol`` outside the guard; inside it the guard flags agree and the course is held in both.

    Inside the guard e is reported as s*phi/G_ref with G_ref the median |grad phi| on the traced contour,
    which is the same only to the trace's precision (1e-3) for phi and -phi.
    """
    assert np.array_equal(a["guard"], b["guard"])
    out = a["guard"] < 0.5
    assert np.count_nonzero(~out) >= 1 and np.count_nonzero(out) > 100
    for key in COMPARED:
        assert np.allclose(a[key][out], b[key][out], rtol=tol, atol=tol), key
    assert np.allclose(a["e"][~out], b["e"][~out], rtol=1e-2)
    assert np.all(a["omega"][~out] == 0) and np.all(b["omega"][~out] == 0)


def _states_with_guard_hits(n: int, seed: int, points: list[tuple[float, float]]) -> tuple[np.ndarray, ...]:
    x, y, chi, v = _random_states(n, seed)
    for i, (px, py) in enumerate(points):  # a few states inside each guard disc
        x[i], y[i] = px + 0.7, py - 0.4
    return x, y, chi, v


def test_negated_phi_with_the_other_sign_is_the_same_law():
    phi = parse_path("implicit: (x**2 + y**2)**2 - 2*40**2*(x**2 - y**2) - (50**4 - 40**4)").phi
    states = _states_with_guard_hits(300, 4, [(0.0, 0.0), (40.0, 0.0), (-40.0, 0.0)])
    for s in (1, -1):
        a = _terms(derive(implicit_path(phi, s)).program, states)
        b = _terms(derive(implicit_path(-phi, -s)).program, states)
        _assert_same_law(a, b, 1e-10)


def test_mirrored_scenario_gives_the_mirrored_trajectory():
    """Reflecting y -> -y turns a CCW run into a CW one: same x, effort and settle; y, chi and e negated."""
    wind_dir = 30.0
    a = simulate(
        parse_path(ELLIPSE, "ccw"), "proposed", (120.0, -60.0, math.radians(170.0)), Model.from_degrees(10, 5, wind_dir), duration=14.0
    )
    b = simulate(
        parse_path(ELLIPSE, "cw"), "proposed", (120.0, 60.0, math.radians(-170.0)), Model.from_degrees(10, 5, -wind_dir), duration=14.0
    )
    assert np.max(np.abs(a.history["x"] - b.history["x"])) < 1e-8
    assert np.max(np.abs(a.history["y"] + b.history["y"])) < 1e-8
    assert np.max(np.abs(a.history["chi"] + b.history["chi"])) < 1e-9
    assert np.max(np.abs(a.history["e"] + b.history["e"])) < 1e-9  # a reflection swaps left and right
    assert a.metrics.settled and b.metrics.settling_time_s == pytest.approx(a.metrics.settling_time_s, abs=1e-9)
    assert b.metrics.control_effort == pytest.approx(a.metrics.control_effort, rel=1e-9)


def test_halving_the_step_changes_settle_by_under_1_ms_and_effort_by_under_0_1_percent():
    spec = parse_path(ELLIPSE, "ccw")
    runs = [simulate(spec, "proposed", (120.0, -60.0, math.pi), duration=13.0, dt=dt) for dt in (1e-3, 5e-4)]
    coarse, fine = (r.metrics for r in runs)
    assert coarse.settled and fine.settled
    assert abs(coarse.settling_time_s - fine.settling_time_s) < 1e-3
    assert abs(coarse.control_effort - fine.control_effort) / fine.control_effort < 1e-3


# --- the command line ---------------------------------------------------------------------------------------


def test_cli_flies_the_circle_clockwise_and_reports_metrics(capsys):
    rc = main(["simulate", "--path", CIRCLE, "--direction", "cw", "--start=90,40,180", "--duration", "30", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    # pinned from this simulator (the prototype's Table A gives 15.24 s / 12 / 3, settled on the true distance)
    assert out["settling_time_s"] == pytest.approx(15.2374, abs=2e-3)
    assert out["control_effort"] == pytest.approx(12.170, rel=2e-3)
    assert out["peak_accel"] == pytest.approx(3.358, rel=2e-3)
    assert "s=-1: clockwise" in out["path_description"]
    assert out["curve_flags"]["guard_samples"] == 0


def test_cli_refuses_bad_curve_input_in_one_line(capsys):
    assert main(["simulate", "--path", SINE, "--direction", "cw"]) == 2
    assert main(["simulate", "--path", CIRCLE, "--direction", "up"]) == 2
    assert main(["derive", "--path", "implicit: (x**2 + y**2)**2 - 2*50**2*(x**2 - y**2)"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("acvf: error: ") for line in err)
    assert "parametric" in err[2]
