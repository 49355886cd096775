"""Critical points of implicit curves: found, classified, sized, guarded; singular points on the curve rejected."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acvf_design.codegen.load import load_program
from acvf_design.errors import PathDomainError
from acvf_design.laws.derive import derive
from acvf_design.paths import parse_path
from acvf_design.paths.critical_points import classify
from acvf_design.sim.simulate import simulate

CIRCLE = "implicit: x**2 + y**2 - 2500"
ELLIPSE = "implicit: x**2/6400 + y**2/1600 - 1"
CASSINI = "implicit: (x**2 + y**2)**2 - 2*40**2*(x**2 - y**2) - (50**4 - 40**4)"
SUPERELLIPSE = "implicit: (x/60)**4 + (y/40)**4 - 1"
LEMNISCATE = "implicit: (x**2 + y**2)**2 - 2*50**2*(x**2 - y**2)"


def _points(text: str, **options) -> list:
    return list(parse_path(text, **options).critical.points)


def _at(points, x, y):
    matches = [p for p in points if math.hypot(p.x - x, p.y - y) < 1e-9]
    assert len(matches) == 1, (x, y, points)
    return matches[0]


def test_circle_and_its_negation_have_one_extremum_at_the_centre():
    (p,) = _points(CIRCLE)
    assert (p.x, p.y, p.kind) == (0.0, 0.0, "minimum")
    assert p.hessian_eigenvalues == pytest.approx((2.0, 2.0))
    assert p.distance_to_curve == pytest.approx(50.0, abs=1e-6)
    (q,) = _points("implicit: 2500 - x**2 - y**2")
    assert q.kind == "maximum"


def test_ellipse_centre_is_a_minimum_with_the_hessian_of_the_semi_axes():
    (p,) = _points(ELLIPSE)
    assert p.kind == "minimum" and (p.x, p.y) == (0.0, 0.0)
    assert p.hessian_eigenvalues == pytest.approx((2 / 6400, 2 / 1600), rel=1e-12)
    assert p.distance_to_curve == pytest.approx(40.0, abs=1e-6)


def test_cassini_oval_has_a_saddle_between_two_minima():
    points = _points(CASSINI)
    assert len(points) == 3
    assert _at(points, 0.0, 0.0).kind == "saddle"
    for x in (-40.0, 40.0):
        focus = _at(points, x, 0.0)
        assert focus.kind == "minimum"
        assert focus.phi == pytest.approx(-(50.0**4))  # phi(±c, 0) = -a⁴
    # the oval crosses the y axis at y = ±sqrt(a² - c²) = ±30
    assert _at(points, 0.0, 0.0).distance_to_curve == pytest.approx(30.0, abs=1e-6)


def test_superellipse_centre_is_degenerate_and_behaves_as_a_minimum():
    (p,) = _points(SUPERELLIPSE)
    assert p.kind == "degenerate" and (p.x, p.y) == (0.0, 0.0)
    assert p.hessian_eigenvalues == (0.0, 0.0)
    assert "minimum" in p.detail


def test_non_polynomial_phi_is_searched_numerically():
    report = parse_path("implicit: cosh(x/30) - cosh(y/30) - 0.5").critical
    assert report.method == "numeric"
    (p,) = report.points
    assert p.kind == "saddle" and abs(p.x) < 1e-9 and abs(p.y) < 1e-9
    (q,) = _points("implicit: exp((x**2 + y**2)/2500) - E")
    assert q.kind == "minimum" and math.hypot(q.x, q.y) < 1e-9
    assert q.distance_to_curve == pytest.approx(50.0, abs=1e-6)


def test_classification_from_hessian_eigenvalues():
    assert classify((1.0, 2.0), 1.0) == "minimum"
    assert classify((-2.0, -1.0), 1.0) == "maximum"
    assert classify((-1.0, 1.0), 1.0) == "saddle"
    assert classify((1e-9, 1.0), 1.0) == "degenerate"


@pytest.mark.parametrize(
    "text, message",
    [
        (LEMNISCATE, "self-intersection or cusp"),
        ("implicit: y**2 - x**3", "self-intersection or cusp"),
        ("implicit: cosh(x/30) - cosh(y/30)", "self-intersection or cusp"),
        ("implicit: (x**2 + y**2 - 2500)**2", "curve of singular points"),
    ],
)
def test_a_singular_point_on_the_curve_is_rejected_pointing_to_the_parametric_form(text, message):
    with pytest.raises(PathDomainError, match=message) as info:
        parse_path(text)
    assert "parametric: X(t), Y(t); t in [A, B]" in str(info.value)
    assert "\n" not in str(info.value)


def test_turn_limit_radius_follows_the_hessian():
    """|grad chi_t| = 1/r around an isotropic extremum; the ellipse's 4:1 Hessian makes it 4/r at worst."""
    (p,) = _points(CIRCLE, v_g_max=15.0, omega_max=1.0)
    assert p.turn_limit_radius_m == pytest.approx(15.0, rel=1e-4)
    (q,) = _points(ELLIPSE, v_g_max=15.0, omega_max=3.0)
    assert q.turn_limit_radius_m == pytest.approx(4 * 15.0 / 3.0, rel=1e-4)
    report = parse_path(CIRCLE).critical
    assert report.radius_estimate_m == 15.0


def test_gradient_scale_along_the_curve_and_effective_gain_of_the_raw_error():
    circle = parse_path(CIRCLE).critical
    assert (circle.grad_min, circle.grad_max) == pytest.approx((100.0, 100.0), rel=1e-6)
    assert circle.k_eff(0.12) == pytest.approx((12.0, 12.0), rel=1e-6)
    ellipse = parse_path(ELLIPSE).critical
    assert ellipse.k_eff(0.12) == pytest.approx((0.003, 0.006), rel=1e-3)


def test_guard_radius_is_capped_at_half_the_distance_to_the_curve():
    (p,) = _points("implicit: x**2 + y**2 - 9", guard_radius=5.0)
    assert p.guard_radius_m == pytest.approx(1.5, rel=1e-6)
    (q,) = _points(CIRCLE, guard_radius=5.0)
    assert q.guard_radius_m == 5.0


@pytest.mark.parametrize("text", [CIRCLE, ELLIPSE, CASSINI, SUPERELLIPSE])
def test_generated_law_is_finite_and_holds_course_exactly_at_each_critical_point(text):
    der = derive(parse_path(text, "cw"))
    for module in ("numpy", "math"):
        fn = load_program(der.program, backend=module)
        for p in der.spec.critical.points:
            for chi in (0.0, 2.0):
                out = fn(p.x, p.y, chi, 12.0, **der.program.defaults())
                assert all(math.isfinite(float(v)) for v in out.values()), out
                assert float(out["guard"]) == 1.0
                assert float(out["chi_c"]) == chi and float(out["omega"]) == 0.0
        # just outside the guard disc the law is the unguarded formula again; around a degenerate point
        # (|grad phi| ~ r³) the gradient backstop |grad phi| < 1e-3 min_curve |grad phi| reaches farther
        p = der.spec.critical.points[0]
        r = 1.05 * p.guard_radius_m if p.kind != "degenerate" else 6.0
        inside = fn(p.x + 0.95 * p.guard_radius_m, p.y, 0.0, 12.0, **der.program.defaults())
        out = fn(p.x + r, p.y, 1.0, 12.0, **der.program.defaults())  # chi = 1 is off chi_d: omega != 0
        assert float(inside["guard"]) == 1.0
        assert float(out["guard"]) == 0.0 and float(out["omega"]) != 0.0


@pytest.mark.parametrize("text, at", [(CIRCLE, (0.0, 0.0)), (ELLIPSE, (0.0, 0.0)), (CASSINI, (0.0, 0.0)), (CASSINI, (40.0, 0.0))])
def test_a_start_exactly_at_a_critical_point_gives_a_finite_flagged_settled_run(text, at):
    from acvf_design.paths import flag_summary

    result = simulate(parse_path(text, "ccw"), "proposed", (*at, 0.0), duration=16.0)
    flags = flag_summary(result.history)
    assert flags["guard_at_start"] and flags["time_in_guard_s"] > 0
    for key in ("x", "y", "e", "chi_c", "a_u"):
        assert np.all(np.isfinite(result.history[key])), key
    m = result.metrics
    assert m.settled and m.settling_time_s < 15.0
    assert m.peak_accel < 30.0  # the unguarded law demands 166-316 m/s² within 0.6 m of these points


def test_a_point_where_phi_is_not_differentiable_falls_in_the_guard_not_in_nan():
    """sqrt(x² + y²) - 50 has no critical point the search can find, but its gradient is 0/0 at the centre."""
    der = derive(parse_path("implicit: sqrt(x**2 + y**2) - 50", "ccw"))
    assert der.spec.critical.points == ()
    out = load_program(der.program)(np.array([0.0, 10.0]), np.array([0.0, 0.0]), 0.3, 10.0, **der.program.defaults())
    values = {k: np.broadcast_to(np.asarray(v, dtype=float), (2,)) for k, v in out.items()}
    assert all(np.all(np.isfinite(v)) for v in values.values())
    assert values["guard"].tolist() == [1.0, 0.0]
    assert values["chi_c"][0] == 0.3 and values["e"][0] == pytest.approx(-50.0)
    # the scalar simulator, whose math backend raises on 0/0, refuses in one line instead
    with pytest.raises(PathDomainError, match="undefined or not finite at x = 0, y = 0"):
        simulate(der, "proposed", (0.0, 0.0, 0.0), duration=1.0, engine="scalar")
