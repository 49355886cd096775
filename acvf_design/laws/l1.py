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
closest point, is clipped to ±45° (ArduPilot clips sin ν1 to ±0.7071), and η is clipped to ±π/2 as there.
Not modelled: ArduPilot's cross-track integrator (``NAVL1_XTRACK_I`` = 0.02, active near the track only)
and its loiter/waypoint-switch logic.

On a parametric curve the closest point is the curve's own projection (the ``w_prev -> w_star`` program)
and the point at distance L1 ahead is found by a 16-point scan of the parameter, 6 bisection and 3 Newton
steps (:func:`acvf_design.laws.closest.curve_point_at_distance`); it is the first such point along the
direction of travel. An implicit curve is refused (write it in parametric form).

The command is a turn rate: ω = a / V = K V sin η / L1 (so that a_u = v_g χ̇ = a), and χ_c = χ + ω/α.
Because K ≠ 2 for ζ ≠ 1/√2, on a curved path the steady state is off the path (ArduPilot issue #2650:
"cross-track error does not converge to zero on curves"); the comparison shows it.
"""

from __future__ import annotations

import math

import sympy as sp

from acvf_design import symbols as S
from acvf_design.geometry.base import Geometry
from acvf_design.laws.base import ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.laws.closest import clip, path_point_at_distance, path_projection
from acvf_design.program import Param

PERIOD = Param("period", 17.0, "L1 period T, s (L1 = ζ T V/π)", "ArduPilot AP_L1_Control NAVL1_PERIOD default 17 s")
DAMPING = Param("damping", 0.75, "L1 damping ζ (K = 4ζ²)", "ArduPilot AP_L1_Control NAVL1_DAMPING default 0.75")
CAPTURE = Param(
    "capture", math.pi / 4, "largest approach angle to the path, rad", "ArduPilot AP_L1_Control: sin(ν1) clipped to ±0.7071 (45°)"
)

L1_DIST = S.real("l1_distance")
ETA_L1 = S.real("eta_l1")
BEARING = S.real("ref_bearing")


class L1Law(Law):
    """L1/NLGL: a = 4ζ² V²/L1 sin η toward the path point at distance L1 = ζ T V/π (ArduPilot gains)."""

    name = "l1"
    title = "L1 / NLGL, a = K V^2/L1 sin(eta), K = 4 zeta^2, L1 = zeta T V/pi (ArduPilot parameterisation)"
    citation = "Park, Deyst, How, 'A New Nonlinear Guidance Logic for Trajectory Tracking', AIAA GNC 2004; ArduPilot AP_L1_Control"
    params = (PERIOD, DAMPING, CAPTURE, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        period, damping, capture, alpha = (p.symbol for p in self.params)
        proj = path_projection(geometry, self.name)
        steps = list(proj.steps)
        steps.append((L1_DIST, damping * period * S.v_g / sp.pi))
        ref_steps, x_ref, y_ref = path_point_at_distance(geometry, proj, L1_DIST)
        steps += ref_steps
        # Bearing of the reference point relative to the tangent at the closest point; where the path is
        # farther than L1 there is no reference point and the approach is perpendicular before the clip.
        relative = sp.Piecewise(
            (wrap(sp.atan2(y_ref - S.y, x_ref - S.x) - proj.chi_tc), sp.Abs(proj.distance) < L1_DIST),
            (sp.sign(proj.distance) * sp.pi / 2, True),
        )
        steps += [
            (BEARING, proj.chi_tc + clip(relative, -capture, capture)),
            (CHI_D, BEARING),
            (CHI_TILDE, wrap(S.chi - CHI_D)),
            (ETA_L1, clip(wrap(BEARING - S.chi), -sp.pi / 2, sp.pi / 2)),
            (OMEGA, 4 * damping**2 * S.v_g * sp.sin(ETA_L1) / L1_DIST),
            (CHI_C, S.chi + OMEGA / alpha),
        ]
        return steps

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "l1_distance", "eta_l1", "cp_xc", "cp_distance", "cp_residual", "ref_xr")
