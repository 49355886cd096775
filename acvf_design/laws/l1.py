"""L1 / nonlinear guidance logic (NLGL) of Park, Deyst & How (2004) with ArduPilot's period/damping gains.

Sources: S. Park, J. Deyst, J. P. How, "A New Nonlinear Guidance Logic for Trajectory Tracking", AIAA GNC
2004; ArduPilot ``libraries/AP_L1_Control`` (``AP_L1_Control.cpp``) for the parameterisation and defaults.

The lateral acceleration is a = K V²/L1 · sin η, with V the ground speed, η the angle from the ground
velocity to the line from the vehicle to a reference point ON THE PATH at distance L1 ahead, and

    K = 4ζ²,    L1 = ζ T V / π                     (ArduPilot; Park's original is K = 2, ζ = 1/√2).

Defaults: period T = 17 s and damping ζ = 0.75 (ArduPilot ``NAVL1_PERIOD``/``NAVL1_DAMPING``). Wind
enters only through the ground velocity, as in ArduPilot (no wind estimate).

How the reference point is found (fixed steps, :mod:`acvf_design.laws.closest`): the closest point by 5
safeguarded Newton steps; then the point at distance L1 ahead of it by 6 bisection + 3 Newton steps on
|P(X) − p| = L1. Where the path is farther than L1 there is no such point; as in ArduPilot the approach is
then made at the capture angle: the bearing to the reference point, measured from the tangent at the
closest point, is clipped to ±45° (ArduPilot clips sin ν1 to ±0.7071). η is ArduPilot's ``Nu = Nu1 + Nu2``:
the clipped bearing ν1 plus the wrapped angle from the ground velocity to the tangent, summed WITHOUT
wrapping and then clipped to ±π/2, as ``AP_L1_Control::update_waypoint`` does. Where the course is more
than 180° − |ν1| from the track (|ν1 + ν2| > π) this turns the other way from a wrapped bearing
error; following ArduPilot's sign there is what makes the law ArduPilot's on a straight line.
Not modelled: ArduPilot's cross-track integrator (``NAVL1_XTRACK_I`` = 0.02, active near the track only)
and its loiter/waypoint-switch logic.

On a parametric curve the closest point is the curve's own projection (the ``w_prev -> w_star`` program)
and the point at distance L1 ahead is found by a 16-point scan of the parameter, 6 bisection and 3 Newton
steps (:func:`acvf_design.laws.closest.curve_point_at_distance`); it is the first such point along the
direction of travel. An implicit curve is refused (write it in parametric form).

The command is a bank: ArduPilot turns the lateral acceleration into roll = atan(a / (g cos θ)) (θ the
pitch, 0 here), so the law's output ``a_cmd`` = a is flown by the vehicle model as the coordinated turn
at bank atan(a/g), whose course rate is a cos(χ − ψ)/V_g with the true wind's crab angle
(:func:`acvf_design.sim.model.course_rate`; the same realisation as NPFG and GVF). ``chi_c`` = χ + ω/α
with ω = a/V is that command in still air (what the generated code reports as the course command).
Because K ≠ 2 for ζ ≠ 1/√2, on a curved path the steady state is off the path (ArduPilot issue #2650:
"cross-track error does not converge to zero on curves"); the comparison shows it.
"""

from __future__ import annotations

import math

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.geometry.level_set import Geometry
from acvf_design.laws.base import A_CMD, ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.laws.closest import clip, path_point_at_distance, path_projection
from acvf_design.program import Param

PERIOD = Param("period", 17.0, "L1 period T, s (L1 = ζ T V/π)", "ArduPilot AP_L1_Control NAVL1_PERIOD default 17 s")
DAMPING = Param("damping", 0.75, "L1 damping ζ (K = 4ζ²)", "ArduPilot AP_L1_Control NAVL1_DAMPING default 0.75")
CAPTURE = Param(
    "capture", math.pi / 4, "largest approach angle to the path, rad", "ArduPilot AP_L1_Control: sin(ν1) clipped to ±0.7071 (45°)"
)

L1_DIST = sym.real("l1_distance")
ETA_L1 = sym.real("eta_l1")
BEARING = sym.real("ref_bearing")
NU1 = sym.real("l1_nu1")


class L1Law(Law):
    """L1/NLGL (Park et al.; ArduPilot gains): a = 4ζ² V²/L1 sin η toward the path point at distance L1 = ζ T V/π.

    Examples
    --------
    >>> [(p.name, p.default) for p in L1Law.params][:2]
    [('period', 17.0), ('damping', 0.75)]
    """

    name = "l1"
    title = "L1 (Park et al.; ArduPilot gains): a = K V^2/L1 sin(eta), K = 4 zeta^2, L1 = zeta T V/pi"
    citation = "Park, Deyst, How, 'A New Nonlinear Guidance Logic for Trajectory Tracking', AIAA GNC 2004; ArduPilot AP_L1_Control"
    params = (PERIOD, DAMPING, CAPTURE, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        period, damping, capture, alpha = (p.symbol for p in self.params)
        proj = path_projection(geometry, self.name)
        steps = list(proj.steps)
        steps.append((L1_DIST, damping * period * sym.v_g / sp.pi))
        ref_steps, x_ref, y_ref = path_point_at_distance(geometry, proj, L1_DIST)
        steps += ref_steps
        # Bearing of the reference point relative to the tangent at the closest point; where the path is
        # farther than L1 there is no reference point and the approach is perpendicular before the clip.
        relative = sp.Piecewise(
            (wrap(sp.atan2(y_ref - sym.y, x_ref - sym.x) - proj.chi_tc), sp.Abs(proj.distance) < L1_DIST),
            (sp.sign(proj.distance) * sp.pi / 2, True),
        )
        steps += [
            (NU1, clip(relative, -capture, capture)),
            (BEARING, proj.chi_tc + NU1),
            (CHI_D, BEARING),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            # ArduPilot: Nu = Nu1 + Nu2 (Nu2 the wrapped angle from the velocity to the track), not wrapped, then clipped
            (ETA_L1, clip(NU1 + wrap(proj.chi_tc - sym.chi), -sp.pi / 2, sp.pi / 2)),
            (A_CMD, 4 * damping**2 * sym.v_g**2 * sp.sin(ETA_L1) / L1_DIST),
            (OMEGA, A_CMD / sym.v_g),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]
        return steps

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "a_cmd", "l1_distance", "eta_l1", "cp_xc", "cp_distance", "cp_residual", "ref_xr")


__all__ = ["L1Law"]
