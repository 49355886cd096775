"""Parametric curves: the closest-point identities of docs/curves.md §2, the stateful projection, the flags,
the generated C, and closed-loop flights."""

from __future__ import annotations

import math
import shutil
import subprocess
from functools import cache

import numpy as np
import pytest
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_program
from acvf_design.errors import PathDomainError
from acvf_design.geometry.parametric import closest_parameter, project_points
from acvf_design.laws.derive import derive
from acvf_design.laws.generate import generated_folder
from acvf_design.paths import flag_summary, parse_path
from acvf_design.sim.simulate import simulate

ELLIPSE = "parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]"
CIRCLE = "parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"
EIGHT = "parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]"


# --- §2 identities, symbolic, for a generic curve ----------------------------------------------------------

w, lam = sp.symbols("w lambda", real=True)
X, Y = sp.Function("X")(w), sp.Function("Y")(w)
dX, dY = sp.diff(X, w), sp.diff(Y, w)


@pytest.mark.parametrize("d", [1, -1])
def test_error_rate_at_the_closest_point_is_v_sin_of_the_course_difference(d):
    """With p = r(w) + lambda n (so F = (r - p)·r' = 0) and w moving as w_dot = v (r'·c)/F'."""
    speed = sp.sqrt(dX**2 + dY**2)
    px, py = X + lam * dY / speed, Y - lam * dX / speed
    x, y = sp.symbols("x y", real=True)
    e = d * ((x - X) * dY - (y - Y) * dX) / speed
    F = (X - x) * dX + (Y - y) * dY
    Fp = sp.diff(F, w)
    v, chi = sym.v_g, sym.chi
    w_dot = -(sp.diff(F, x) * v * sp.cos(chi) + sp.diff(F, y) * v * sp.sin(chi)) / Fp
    assert sp.simplify(w_dot - v * (dX * sp.cos(chi) + dY * sp.sin(chi)) / Fp) == 0
    e_dot = sp.diff(e, x) * v * sp.cos(chi) + sp.diff(e, y) * v * sp.sin(chi) + sp.diff(e, w) * w_dot
    e_dot = e_dot.subs({x: px, y: py})
    sin_t, cos_t = d * dY / speed, d * dX / speed  # chi_t = atan2(d Y', d X')
    assert sp.simplify(e_dot - v * (sin_t * sp.cos(chi) - cos_t * sp.sin(chi))) == 0
    # the error at p = r + lambda n is lambda d: the signed distance, > 0 on the right of travel
    assert sp.simplify(e.subs({x: px, y: py}) - d * lam) == 0


def test_tangent_course_rate_is_curvature_times_parameter_rate():
    for d in (1, -1):
        chi_t = sp.atan2(d * dY, d * dX)
        assert sp.simplify(sp.diff(chi_t, w) - (dX * sp.diff(dY, w) - dY * sp.diff(dX, w)) / (dX**2 + dY**2)) == 0


# --- the projection ------------------------------------------------------------------------------------------


@cache
def _derived(text: str, direction: str = "ccw"):
    return derive(parse_path(text, direction))


def _law(text: str, direction: str = "ccw"):
    der = _derived(text, direction)
    return der, load_program(der.program, backend="math"), der.program.defaults()


def test_closest_point_on_a_circle_equals_the_implicit_law_with_phi_r_minus_R():
    par, fp, defaults = _law(CIRCLE, "cw")
    imp = _derived("implicit: sqrt(x**2 + y**2) - 50", "cw")
    fi = load_program(imp.program, backend="math")
    rng = np.random.default_rng(5)
    for _ in range(300):
        r, a = rng.uniform(5.0, 150.0), rng.uniform(-math.pi, math.pi)
        x, y, chi, v = r * math.cos(a), r * math.sin(a), rng.uniform(-math.pi, math.pi), rng.uniform(5, 15)
        p = fp(x, y, chi, v, a + rng.normal(0, 0.01), **defaults)
        q = fi(x, y, chi, v, **imp.program.defaults())
        for key in ("e", "chi_t_dot", "chi_tilde", "chi_c", "e_dot", "omega"):
            assert p[key] == pytest.approx(q[key], abs=1e-9), key
        assert math.remainder(p["chi_t"] - q["chi_t"], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    # and the closed loop: the same trajectory
    start = (90.0, 40.0, math.pi)
    a = simulate(par, "proposed", start, duration=5.0)
    b = simulate(imp, "proposed", start, duration=5.0)
    for key in ("x", "y", "chi", "e"):
        assert np.max(np.abs(a.history[key] - b.history[key])) < 1e-9, key


def test_warm_start_converges_to_the_dense_global_projection():
    der, f, defaults = _law(ELLIPSE)
    rng = np.random.default_rng(6)
    for _ in range(200):
        x, y = rng.uniform(-150, 150), rng.uniform(-150, 150)
        w0 = closest_parameter(der.spec, x, y)
        out = f(x, y, 0.3, 10.0, w0, **defaults)
        # the stationary condition F = 0 holds, and it is the global minimum of the distance (4000 samples)
        wx, wy = 80 * math.cos(out["w_star"]), 40 * math.sin(out["w_star"])
        F = (wx - x) * -80 * math.sin(out["w_star"]) + (wy - y) * 40 * math.cos(out["w_star"])
        assert abs(F) < 1e-7 * 80 * 150
        ts = np.linspace(0, 2 * np.pi, 4001)
        dmin = np.min(np.hypot(80 * np.cos(ts) - x, 40 * np.sin(ts) - y))
        assert abs(out["e"]) == pytest.approx(dmin, abs=1e-3)
        assert out["reseeded"] == 0.0 and out["jump"] == 0.0


def test_caller_side_projection_runs_the_generated_newton_step_and_agrees_with_the_program():
    """project_points (the OCP's and the verification's placement) takes the program's own Newton step."""
    der, f, defaults = _law(ELLIPSE)
    rng = np.random.default_rng(11)
    x, y = rng.uniform(-150, 150, 300), rng.uniform(-150, 150, 300)
    w = project_points(der.spec, x, y)
    program_w = np.array([f(xi, yi, 0.3, 10.0, closest_parameter(der.spec, xi, yi), **defaults)["w_star"] for xi, yi in zip(x, y, strict=True)])
    gap = np.abs(np.angle(np.exp(1j * (w - program_w))))
    assert np.max(gap) < 1e-9
    # the orthogonality condition F = (r - p)·r' = 0 holds at every projected parameter
    F = (80 * np.cos(w) - x) * -80 * np.sin(w) + (40 * np.sin(w) - y) * 40 * np.cos(w)
    assert np.max(np.abs(F)) < 1e-7 * 80 * 150


def test_a_bad_warm_start_is_reseeded_by_the_unrolled_global_search_and_flagged_as_a_jump():
    der, f, defaults = _law(ELLIPSE)
    out = f(100.0, 10.0, 0.0, 10.0, math.pi, **defaults)  # w_prev on the far side
    assert out["reseeded"] == 1.0 and out["jump"] == 1.0
    assert out["w_star"] == pytest.approx(closest_parameter(der.spec, 100.0, 10.0), abs=2e-3)
    assert out["e"] == pytest.approx(math.hypot(100.0 - 80 * math.cos(out["w_star"]), 10.0 - 40 * math.sin(out["w_star"])), abs=1e-9)


def test_hysteresis_keeps_the_tracked_branch_across_the_medial_axis():
    """At (0, 0.5) top and bottom are 39.5 and 40.5 m away: the warm (bottom) branch is kept; at (0, 20) it is not."""
    der, f, defaults = _law(ELLIPSE)
    kept = f(0.0, 0.5, 0.0, 10.0, 1.5 * math.pi, **defaults)
    assert kept["w_star"] == pytest.approx(1.5 * math.pi, abs=1e-9) and kept["reseeded"] == 0.0
    switched = f(0.0, 20.0, 0.0, 10.0, 1.5 * math.pi, **defaults)
    assert switched["w_star"] == pytest.approx(0.5 * math.pi, abs=1e-9) and switched["reseeded"] == 1.0


def test_the_evolute_is_flagged_and_the_course_held_instead_of_failing_silently():
    der, f, defaults = _law(CIRCLE)
    for w_prev in (0.0, 2.0):
        out = f(0.0, 0.0, 0.7, 10.0, w_prev, **defaults)  # the circle's centre: F' = |r'|² - R² = 0
        assert all(math.isfinite(v) for v in out.values())
        assert out["evolute"] == 1.0 and out["guard"] == 1.0
        assert out["chi_c"] == 0.7 and out["omega"] == 0.0
    away = f(0.0, 10.0, 0.7, 10.0, 0.5 * math.pi, **defaults)  # 1 - kappa e = 0.2 > delta
    assert away["evolute"] == 0.0 and away["omega"] != 0.0
    result = simulate(der, "proposed", (0.0, 0.0, 0.0), duration=11.0)
    flags = flag_summary(result.history)
    assert flags["guard_at_start"] and result.metrics.settled
    assert result.metrics.peak_accel < 30.0  # the unguarded projection: effort 2e29, peak 2e16 (prototype)


def test_open_curves_clamp_the_parameter_and_stopping_curves_are_rejected():
    der, f, defaults = _law("parametric: t, 0.01*t**2; t in [-50, 50]")
    assert not der.spec.closed
    out = f(80.0, 0.0, 0.0, 10.0, 40.0, **defaults)
    assert out["w_star"] == 50.0
    with pytest.raises(PathDomainError, match="stops at t = 0"):
        parse_path("parametric: t**3, t**2; t in [-1, 1]")


def test_figure_eight_is_closed_without_rotation_and_its_crossing_is_reported():
    spec = parse_path(EIGHT, "cw")
    trace = spec.trace
    assert spec.closed and not trace.has_rotation and spec.direction == -1
    assert len(trace.self_intersections) == 1 and np.allclose(trace.self_intersections[0], (0.0, 0.0), atol=1e-3)
    # the ellipse's tightest turn is at the ends of its major axis: 1/kappa_max = b²/a
    assert parse_path(ELLIPSE).trace.min_radius_of_curvature == pytest.approx(40**2 / 80, rel=1e-6)
    assert "no net rotation" in spec.describe()
    assert parse_path(ELLIPSE, "cw").direction == -1 and parse_path(ELLIPSE, "ccw").direction == 1


def test_figure_eight_is_flown_through_its_crossing_without_a_jump():
    result = simulate(_derived(EIGHT, "ccw"), "proposed", (50.0, -35.0, math.pi), duration=13.0)
    flags = flag_summary(result.history)
    assert result.metrics.settled and result.metrics.settling_time_s < 7.0
    assert flags["jump_samples"] == 0 and flags["guard_samples"] == 0
    # after settling it flies through the crossing (0, 0) from one lobe into the other, within the band
    h = result.history
    settled = h["t"] > result.metrics.settling_time_s
    assert np.min(np.hypot(h["x"][settled], h["y"][settled])) < 0.2
    assert h["x"][settled].min() < -20 and h["x"][settled].max() > 10


def test_halving_the_step_changes_settle_by_under_1_ms_and_effort_by_under_0_1_percent():
    der = _derived(ELLIPSE, "ccw")
    coarse, fine = (simulate(der, "proposed", (90.0, 0.0, math.pi / 2), duration=7.5, dt=dt).metrics for dt in (1e-3, 5e-4))
    assert coarse.settled and fine.settled
    assert abs(coarse.settling_time_s - fine.settling_time_s) < 1e-3
    assert abs(coarse.control_effort - fine.control_effort) / fine.control_effort < 1e-3


# --- generated code -------------------------------------------------------------------------------------------


def test_generated_code_carries_the_caller_owned_state_and_allocates_nothing(tmp_path):
    der = _derived(EIGHT)
    files = generated_folder(der)
    header, source = files["guidance.h"], files["guidance.c"]
    assert "double w_prev, const acvf_params *p, acvf_terms *out" in header
    assert "w_star" in header and "guard" in header
    assert "malloc" not in source and "static" not in source
    assert "def guidance(x, y, chi, v_g, w_prev, *" in files["guidance.py"]
    if shutil.which("cc") is None:
        pytest.skip("no C compiler on this machine")
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    rng = np.random.default_rng(7)
    states = [(rng.uniform(-100, 100), rng.uniform(-80, 80), rng.uniform(-3, 3), rng.uniform(5, 15), rng.uniform(-1, 7)) for _ in range(40)]
    calls = "\n".join(
        f'    acvf_guidance({x!r}, {y!r}, {c!r}, {v!r}, {w0!r}, &p, &o); printf("%.17g %.17g %.17g %.17g\\n", o.e, o.chi_c, o.w_star, o.guard);'
        for x, y, c, v, w0 in states
    )
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "guidance.h"\nint main(void) {\n    acvf_params p = {0.12, 1.0, 1.0, 1.0};\n'
        f"    acvf_terms o;\n{calls}\n    return 0;\n}}\n"
    )
    exe = tmp_path / "main"
    subprocess.run(
        ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "main.c", "guidance.c", "-lm", "-o", str(exe)],
        cwd=tmp_path,
        check=True,
    )
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split("\n")
    f = load_program(der.program, backend="math")
    for (x, y, c, v, w0), line in zip(states, lines, strict=False):
        ref = f(x, y, c, v, w0, **der.program.defaults())
        got = [float(s) for s in line.split()]
        assert got == pytest.approx([ref["e"], ref["chi_c"], ref["w_star"], ref["guard"]], abs=1e-9)
