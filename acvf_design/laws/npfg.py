"""PX4's nonlinear path-following guidance (NPFG), lateral part, on the closest point of an explicit path or parametric curve.

Sources: T. Stastny, R. Siegwart, "On Flying Backwards: Preventing Run-away of Small, Low-speed, Fixed-wing
UAVs in Strong Winds", IROS 2019; PX4 ``src/lib/npfg/npfg.cpp`` (``guideToPath`` and helpers).

Written in vector form, so PX4's NED (clockwise) frame carries over to this toolkit's counter-clockwise
frame unchanged (every cross product and turn changes sign together). With p_c, t̂ the closest point and
unit tangent, n̂ the left normal, w the wind, v_a the airspeed and V_g the ground speed:

- signed track error e_t = t̂ × (p − p_c) (> 0 with the vehicle left of the path);
- track-error bound e_b = V_g T ζ (for V_g > 1 m/s; PX4's 0.5 T ζ (V_g² + 1) below), ē = min(|e_t|/e_b, 1);
- look-ahead angle θ_l = (π/2)(ē − 1)², bearing b̂ = cos θ_l (−sign(e_t) n̂) + sin θ_l t̂, χ_d = atan2(b̂);
- bearing feasibility f(b̂) = sin²((π/2) sat((v_a − |w × b̂|)/1.5, 0, 1)) (|w| when w·b̂ < 0), on the bearing
  and on the track;
- reference air velocity from the wind triangle that makes the ground velocity lie along b̂, and the
  heading-error acceleration a = k_p (v_a × v_a,ref)/v_a (k_p v_a with the turn sign beyond 90°),
  k_p = 4πζ/T;
- curvature feed-forward v_a (1 + w·t̂ / sqrt(v_a² − (w × t̂)²)) κ_p max(V_g·t̂, 0), κ_p = κ/max(1 − κ e_t,
  0.5|κ|), scaled by f(b̂) f(t̂) sin²θ_l.

The command is a bank: PX4 commands roll = atan(a/g). The law's output ``a_cmd`` = a is flown by the
vehicle model as that coordinated turn, whose course rate is a cos(χ − ψ)/V_g with the TRUE wind's crab
angle (:func:`acvf_design.sim.model.course_rate`, the same realisation as L1 and GVF). ``chi_c`` = χ + ω/α
with ω = a cos(ψ_a − χ)/V_g, cos(ψ_a − χ) = (V_g − w·ĉ)/v_a from the law's wind estimate, is NPFG's own
prediction of that course rate (equal to the flown one when the estimate is the true wind).

On a parametric curve p_c, t̂ and κ are the curve's own closest point (its ``w_prev -> w_star`` program,
:func:`acvf_design.laws.closest.curve_closest_point`); an implicit curve is refused (write it in
parametric form).

Parameters: period T = 10 s, damping ζ = 0.7 (PX4 ``NPFG_PERIOD``, ``NPFG_DAMPING``); the wind estimate
(w_x, w_y) is a law parameter (``compare`` and the studies set it to the true wind: a perfect estimate).
Not modelled (constant airspeed in this model): the airspeed-reference increase, minimum ground speed and
run-away mitigation for infeasible bearings, and the adaptive period bounds from the roll time constant.
"""

from __future__ import annotations

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.geometry.level_set import Geometry
from acvf_design.laws.base import A_CMD, ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.laws.closest import clip, lazy_max, lazy_min, path_projection
from acvf_design.program import Param

PERIOD = Param("period", 10.0, "NPFG period T, s (k_p = 4πζ/T, e_b = V_g T ζ)", "PX4 NPFG_PERIOD default 10 s")
DAMPING = Param("damping", 0.7, "NPFG damping ζ", "PX4 NPFG_DAMPING default 0.7")
WIND_X = Param("w_x", 0.0, "wind estimate, x component, m/s", "NPFG uses the autopilot's wind estimate; compare sets the true wind", "real")
WIND_Y = Param("w_y", 0.0, "wind estimate, y component, m/s", "NPFG uses the autopilot's wind estimate; compare sets the true wind", "real")

#: PX4 npfg.cpp constants.
AIRSPEED_BUFFER = sp.Rational(3, 2)
MIN_RADIUS = sp.Rational(1, 2)
NPFG_EPSILON = sp.Float(1e-6)


def _r(name: str) -> sp.Symbol:
    return sym.real(f"npfg_{name}")


def _cross(a: tuple[sp.Expr, sp.Expr], b: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    return a[0] * b[1] - a[1] * b[0]


def _dot(a: tuple[sp.Expr, sp.Expr], b: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    return a[0] * b[0] + a[1] * b[1]


def _feasibility(wind_cross: sp.Expr, wind_dot: sp.Expr, airspeed: sp.Expr, wind_speed: sp.Expr) -> sp.Expr:
    cross = sp.Piecewise((wind_speed, wind_dot < 0), (sp.Abs(wind_cross), True))
    return sp.sin(sp.pi / 2 * clip((airspeed - cross) / AIRSPEED_BUFFER, 0, 1)) ** 2


class NpfgLaw(Law):
    """PX4 NPFG lateral guidance: track-error bound, look-ahead bearing, bearing feasibility, curvature feed-forward.

    Examples
    --------
    >>> [(p.name, p.default) for p in NpfgLaw.params][:2]
    [('period', 10.0), ('damping', 0.7)]
    """

    name = "npfg"
    title = "PX4 NPFG lateral guidance (track-error bound, look-ahead angle, bearing feasibility, curvature feed-forward)"
    citation = "Stastny & Siegwart, 'On Flying Backwards...', IROS 2019; PX4 src/lib/npfg"
    params = (PERIOD, DAMPING, WIND_X, WIND_Y, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        period, damping, wx, wy, alpha = (p.symbol for p in self.params)
        proj = path_projection(geometry, self.name)
        steps = list(proj.steps)
        c = (sp.cos(sym.chi), sp.sin(sym.chi))
        w = (wx, wy)
        t = (proj.tx, proj.ty)
        n_left = (-proj.ty, proj.tx)
        air_x, air_y, v_a, w_speed = _r("air_x"), _r("air_y"), _r("airspeed"), _r("wind_speed")
        e_t, e_b, e_bar, theta = _r("track_error"), _r("track_error_bound"), _r("normalised_track_error"), _r("look_ahead")
        b_x, b_y, wcb, wdb = _r("bearing_x"), _r("bearing_y"), _r("wind_cross_bearing"), _r("wind_dot_bearing")
        wct, wdt, feas, feas_t = _r("wind_cross_tangent"), _r("wind_dot_tangent"), _r("feasibility"), _r("feasibility_on_track")
        ref_x, ref_y, lat, kappa_p, ff, accel = (
            _r("air_ref_x"),
            _r("air_ref_y"),
            _r("accel_fb"),
            _r("path_frame_curvature"),
            _r("accel_ff"),
            _r("accel"),
        )
        p_gain, time_const, proximity, air_dot_b = _r("p_gain"), _r("time_const"), _r("track_proximity"), _r("airspeed_on_bearing")
        steps += [
            (air_x, sym.v_g * c[0] - wx),
            (air_y, sym.v_g * c[1] - wy),
            (v_a, sp.sqrt(air_x**2 + air_y**2)),
            (w_speed, sp.sqrt(wx**2 + wy**2)),
            (e_t, -proj.distance),
            (p_gain, 4 * sp.pi * damping / period),
            (time_const, period * damping),
            (e_b, sp.Piecewise((sym.v_g * time_const, sym.v_g > 1), (time_const * (sym.v_g**2 + 1) / 2, True))),
            (e_bar, lazy_min(sp.Abs(e_t) / e_b, 1)),
            (theta, sp.pi / 2 * (e_bar - 1) ** 2),
            (proximity, sp.sin(theta) ** 2),
            (b_x, sp.cos(theta) * (-sp.sign(e_t) * n_left[0]) + sp.sin(theta) * t[0]),
            (b_y, sp.cos(theta) * (-sp.sign(e_t) * n_left[1]) + sp.sin(theta) * t[1]),
            (wcb, _cross(w, (b_x, b_y))),
            (wdb, _dot(w, (b_x, b_y))),
            (wct, _cross(w, t)),
            (wdt, _dot(w, t)),
            (feas, _feasibility(wcb, wdb, v_a, w_speed)),
            (feas_t, _feasibility(wct, wdt, v_a, w_speed)),
            (air_dot_b, sp.sqrt(lazy_max(v_a**2 - wcb**2, 0))),
            (ref_x, air_dot_b * b_x - wcb * b_y),
            (ref_y, wcb * b_x + air_dot_b * b_y),
            (
                lat,
                sp.Piecewise(
                    (
                        p_gain * sp.Piecewise((-v_a, _cross((air_x, air_y), (ref_x, ref_y)) < 0), (v_a, True)),
                        _dot((air_x, air_y), (ref_x, ref_y)) < 0,
                    ),
                    (p_gain * _cross((air_x, air_y), (ref_x, ref_y)) / v_a, True),
                ),
            ),
            (kappa_p, proj.curvature / lazy_max(1 - proj.curvature * e_t, sp.Abs(proj.curvature) * MIN_RADIUS)),
            (
                ff,
                v_a * (1 + wdt / lazy_max(sp.sqrt(lazy_max(v_a**2 - wct**2, 0)), NPFG_EPSILON)) * kappa_p * lazy_max(sym.v_g * _dot(c, t), 0),
            ),
            (accel, lat + feas * feas_t * proximity * ff),
            (A_CMD, accel),
            (CHI_D, sp.atan2(b_y, b_x)),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            (OMEGA, accel * (sym.v_g - _dot(w, c)) / (v_a * sym.v_g)),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]
        return steps

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "a_cmd", "npfg_accel", "npfg_track_error", "npfg_look_ahead", "npfg_feasibility", "cp_residual")


__all__ = ["NpfgLaw"]
