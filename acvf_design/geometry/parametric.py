"""The closest-point error map of a parametric curve (X(w), Y(w)): a stateful, allocation-free program.

``docs/curves.md`` §2. The closest point ``w*`` solves ``F = (r - p)·r' = 0`` with
``F' = |r'|² + (r - p)·r'' > 0``; then, with direction ``d``,

- ``e = d((x - X)Y' - (y - Y)X')/|r'|`` (signed distance, metres, > 0 on the right of travel),
- ``chi_t = atan2(d Y', d X')``, ``e_dot = v_g sin(chi_t - chi)``,
- ``chi_t_dot = (X'Y'' - Y'X'')/|r'|² · v_g (r'·c)/F'``.

On an open curve the parameter is clamped to the domain, so beyond an end ``w*`` is that end and ``e``
is the cross-track distance to the end's tangent line (the curve continued straight), not the
distance to the end point.

**Caller-owned state.** The generated function takes one more input, ``w_prev`` (the caller's last
``w_star``), and returns ``w_star``; nothing is stored between calls, nothing is allocated. Any finite
``w_prev`` is acceptable on the first call.

**Projection design (a fixed program, no loops).**

1. *Warm branch:* ``NEWTON_STEPS`` safeguarded Newton steps from ``w_prev``. Each step is
   ``-F / max(F', delta |r'|², tiny)`` clipped to a sixteenth of the domain, so it always goes downhill
   in distance (a gradient step where ``F' <= delta |r'|²``), and the parameter is wrapped modulo the
   period on closed curves (clamped to the domain on open ones).
2. *Global branch (the reseed):* the distance to ``M`` baked curve samples (spaced at most one minimum
   radius of curvature and pi/16 of tangent turning apart) is unrolled into the
   program as a running minimum (``M`` from the curve's total turning and curvature, 32..256), and
   ``NEWTON_STEPS`` Newton steps refine the best sample.
3. *Choice:* the warm branch is kept unless it is invalid (``F'/|r'|² < delta`` at its result, i.e. at
   or past the evolute) or clearly farther than the global one (``d_warm > (1 + 0.1) d_global + 0.5 m``).
   The hysteresis keeps the projection continuous across the medial axis (where a global projection
   jumps); the reseed catches the first call and the evolute.

**Flags (outputs).** ``evolute`` = 1 where ``F'/|r'|² = 1 - kappa e < delta`` at ``w*`` (the projection
is singular: e.g. the centre of a circle); ``guard`` = ``evolute`` -- the law holds course there
(``omega = 0``, ``chi_c = chi``) and ``chi_t_dot`` is reported 0 instead of blowing up;
``reseeded`` = 1 when the global branch replaced a different warm result; ``jump`` = 1 when
``|w* - w_prev|`` (modulo the period) exceeds a twentieth of the domain. Callers count jumps.

The simulator starts the state with :func:`closest_parameter` (a dense 4000-sample global search,
caller-side, NumPy) and then feeds each accepted step's ``w_star`` back as ``w_prev``.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function, load_program
from acvf_design.geometry.level_set import CHI_T, CHI_T_DOT, E_DOT, GRAD, GUARD, PATH_ERROR, Geometry, hold_course
from acvf_design.paths.specs import PathSpec
from acvf_design.paths.tracing import ParametricTrace, parametric_derivatives, trace_parametric
from acvf_design.program import Program

W_PREV = sym.real("w_prev")
W_STAR = sym.real("w_star")
EVOLUTE = sym.real("evolute")
RESEEDED = sym.real("reseeded")
JUMP = sym.real("jump")
USE_GLOBAL = sym.real("use_global")

#: Newton steps of each branch of the projection.
NEWTON_STEPS = 4
#: ``delta``: the projection is singular where ``F'/|r'|² = 1 - kappa e`` falls below this.
EVOLUTE_DELTA = 0.05
#: A change of w* larger than this fraction of the domain in one call is a jump.
JUMP_FRACTION = 1.0 / 20.0
#: The global branch replaces a valid warm one only when ``d_warm > (1 + REL) d_global + ABS``.
SWITCH_REL = 0.1
SWITCH_ABS = 0.5
#: Bounds on the number of baked coarse samples of the global branch.
MIN_COARSE, MAX_COARSE = 32, 256

#: Outputs a parametric program adds to the contract's.
PARAMETRIC_OUTPUTS = ("w_star", "guard", "evolute", "reseeded", "jump")


def _sym(name: str) -> sp.Symbol:
    return sym.real(name)


def _min(*args: sp.Expr) -> sp.Expr:
    return sp.Min(*args, evaluate=False)


def _max(*args: sp.Expr) -> sp.Expr:
    return sp.Max(*args, evaluate=False)


def _lt(a: sp.Expr, b: sp.Expr) -> sp.Basic:
    return sp.StrictLessThan(a, b, evaluate=False)


class ParametricGeometry(Geometry):
    """Closest-point error map of a parametric curve with a caller-owned parameter state ``w``.

    Parameters
    ----------
    spec
        The parametric curve.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]")
    >>> [s.name for s in geometry(circle).inputs]
    ['x', 'y', 'chi', 'v_g', 'w_prev']
    """

    @cached_property
    def trace(self) -> ParametricTrace:
        trace = self.spec.trace
        return trace if trace is not None else trace_parametric(*self.spec.curve, *self.spec.domain)

    @property
    def inputs(self) -> tuple[sp.Symbol, ...]:
        return sym.STATE_INPUTS + (W_PREV,)

    @cached_property
    def derivatives(self) -> dict[str, sp.Expr]:
        return parametric_derivatives(*self.spec.curve)

    @cached_property
    def lo(self) -> float:
        return float(self.spec.domain[0])

    @cached_property
    def hi(self) -> float:
        return float(self.spec.domain[1])

    @cached_property
    def span(self) -> float:
        return self.hi - self.lo

    @cached_property
    def speed_floor(self) -> float:
        """A tiny positive ``|r'|²`` so that no division is by zero (the curve never stops: checked at parse)."""
        typical = self.trace.length / self.span
        return 1e-12 * max(typical, 1e-12) ** 2

    def at(self, w: sp.Expr) -> dict[str, sp.Expr]:
        """``X, Y, dX, dY, d2X, d2Y`` at parameter ``w``."""
        return {key: expr.xreplace({sym.t: w}) for key, expr in self.derivatives.items()}

    def wrap(self, w: sp.Expr) -> sp.Expr:
        """``w`` into the domain: modulo the period on a closed curve, clamped on an open one."""
        if self.spec.closed:
            return w - sp.Float(self.span) * sp.floor((w - sp.Float(self.lo)) / sp.Float(self.span))
        return _min(sp.Float(self.hi), _max(sp.Float(self.lo), w))

    def difference(self, a: sp.Expr, b: sp.Expr) -> sp.Expr:
        """``a - b``, modulo the period (into [-T/2, T/2)) on a closed curve."""
        if self.spec.closed:
            T = sp.Float(self.span)
            return (a - b) - T * sp.floor((a - b) / T + sp.Rational(1, 2))
        return a - b

    def local_steps(self, w: sp.Expr, prefix: str) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict[str, sp.Symbol]]:
        """Steps assigning the curve at ``w`` and ``speed2 = |r'|²``, ``F``, ``Fp = F'`` there, as named symbols.

        Keeping each quantity its own step keeps every ``Min``/``Max`` argument a symbol, which is what
        makes the program quick to derive and to print.
        """
        names = {key: _sym(f"{prefix}_{key}") for key in ("X", "Y", "dX", "dY", "d2X", "d2Y", "speed2", "F", "Fp")}
        r = self.at(w)
        steps = [(names[key], r[key]) for key in ("X", "Y", "dX", "dY", "d2X", "d2Y")]
        dxp, dyp = names["X"] - sym.x, names["Y"] - sym.y
        steps += [
            (names["speed2"], names["dX"] ** 2 + names["dY"] ** 2),
            (names["F"], dxp * names["dX"] + dyp * names["dY"]),
            (names["Fp"], names["speed2"] + dxp * names["d2X"] + dyp * names["d2Y"]),
        ]
        return steps, names

    def newton_step(self, w: sp.Symbol, local: dict[str, sp.Symbol]) -> sp.Expr:
        """One safeguarded Newton step of ``F = (r - p)·r' = 0`` from ``w`` (always downhill in distance)."""
        fp_safe = _max(local["Fp"], sp.Float(EVOLUTE_DELTA) * local["speed2"], sp.Float(self.speed_floor))
        h = sp.Float(self.span / 16.0)
        return self.wrap(w + _min(h, _max(-h, -local["F"] / fp_safe)))

    def newton_function(self) -> Any:
        """:meth:`newton_step` as a NumPy function ``(x, y, w) -> {"w_next": ...}``: the generated code's step, evaluated outside it."""
        w = _sym("w_in")
        local_steps, local = self.local_steps(w, "n")
        steps = tuple(local_steps) + ((_sym("w_next"), self.newton_step(w, local)),)
        return load_program(Program("acvf_newton_step", (sym.x, sym.y, w), (), steps, ("w_next",)))

    def _branch(self, start: sp.Symbol, tag: str) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Symbol, dict[str, sp.Symbol]]:
        """``NEWTON_STEPS`` Newton steps from ``start``; returns the steps, the result and the curve there."""
        steps: list[tuple[sp.Symbol, sp.Expr]] = []
        prev = start
        for i in range(NEWTON_STEPS):
            local_steps, local = self.local_steps(prev, f"{tag}{i}")
            nxt = _sym(f"w_{tag}{i + 1}")
            steps += local_steps + [(nxt, self.newton_step(prev, local))]
            prev = nxt
        local_steps, local = self.local_steps(prev, f"{tag}{NEWTON_STEPS}")
        return steps + local_steps, prev, local

    @cached_property
    def coarse_count(self) -> int:
        """Number of baked samples of the global branch: 32..256 from total turning and curvature."""
        fn = load_function(self.derivatives, (sym.t,))
        w = np.linspace(self.lo, self.hi, 2001)
        v = fn(w)
        dX, dY = np.broadcast_to(v["dX"], w.shape), np.broadcast_to(v["dY"], w.shape)
        d2X, d2Y = np.broadcast_to(v["d2X"], w.shape), np.broadcast_to(v["d2Y"], w.shape)
        integrate = getattr(np, "trapezoid", None) or np.trapz
        turning = float(integrate(np.abs(dX * d2Y - dY * d2X) / (dX**2 + dY**2), w))
        by_turning = math.ceil(turning / (math.pi / 16))
        rho = self.trace.min_radius_of_curvature
        by_curvature = math.ceil(self.trace.length / rho) if math.isfinite(rho) and rho > 0 else 0
        return int(min(MAX_COARSE, max(MIN_COARSE, by_turning, by_curvature)))

    def coarse_samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(w_j, X_j, Y_j)`` of the global branch."""
        m = self.coarse_count
        w = self.lo + self.span * np.arange(m) / m if self.spec.closed else np.linspace(self.lo, self.hi, m)
        v = load_function(self.derivatives, (sym.t,))(w)
        return w, np.broadcast_to(v["X"], w.shape), np.broadcast_to(v["Y"], w.shape)

    def projection_steps(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The steps that compute ``w_star`` from ``w_prev`` and the position (see the module docstring)."""
        start = _sym("w_a0")
        steps: list[tuple[sp.Symbol, sp.Expr]] = [(start, self.wrap(W_PREV))]
        warm_steps, w_warm, warm = self._branch(start, "a")
        steps += warm_steps
        ws, xs, ys = self.coarse_samples()
        best_d, best_w = _sym("cd_0"), _sym("cw_0")
        steps.append((best_d, (sym.x - sp.Float(xs[0])) ** 2 + (sym.y - sp.Float(ys[0])) ** 2))
        steps.append((best_w, sp.Float(ws[0])))
        for j in range(1, len(ws)):
            d_j = _sym(f"cs_{j}")
            new_w, new_d = _sym(f"cw_{j}"), _sym(f"cd_{j}")
            steps.append((d_j, (sym.x - sp.Float(xs[j])) ** 2 + (sym.y - sp.Float(ys[j])) ** 2))
            steps.append((new_w, sp.Piecewise((sp.Float(ws[j]), _lt(d_j, best_d)), (best_w, True))))
            steps.append((new_d, _min(d_j, best_d)))
            best_w, best_d = new_w, new_d
        start = _sym("w_b0")
        steps.append((start, best_w))
        global_steps, w_global, glob = self._branch(start, "b")
        steps += global_steps
        d_warm, d_global, fpn_warm = _sym("d_warm"), _sym("d_global"), _sym("fpn_warm")
        steps += [
            (d_warm, sp.sqrt((warm["X"] - sym.x) ** 2 + (warm["Y"] - sym.y) ** 2)),
            (d_global, sp.sqrt((glob["X"] - sym.x) ** 2 + (glob["Y"] - sym.y) ** 2)),
            (fpn_warm, warm["Fp"] / _max(warm["speed2"], sp.Float(self.speed_floor))),
        ]
        switch = sp.Or(_lt(fpn_warm, sp.Float(EVOLUTE_DELTA)), _lt(sp.Float(1 + SWITCH_REL) * d_global + sp.Float(SWITCH_ABS), d_warm))
        steps.append((USE_GLOBAL, sp.Piecewise((sp.Float(1.0), switch), (sp.Float(0.0), True))))
        steps.append((W_STAR, sp.Piecewise((w_global, USE_GLOBAL > sp.Rational(1, 2)), (w_warm, True))))
        moved = _lt(sp.Float(1e-9 * self.span), sp.Abs(self.difference(w_global, w_warm)))
        steps.append((RESEEDED, sp.Piecewise((sp.Float(1.0), sp.And(USE_GLOBAL > sp.Rational(1, 2), moved)), (sp.Float(0.0), True))))
        jumped = _lt(sp.Float(JUMP_FRACTION * self.span), sp.Abs(self.difference(W_STAR, W_PREV)))
        steps.append((JUMP, sp.Piecewise((sp.Float(1.0), jumped), (sp.Float(0.0), True))))
        return steps

    # --- the error map at w* -----------------------------------------------------------------------------

    def error_map(self, r: dict[str, sp.Expr]) -> dict[str, sp.Basic]:
        """``e``, ``chi_t``, ``chi_t_dot`` and the evolute condition from the curve values ``r`` at ``w*``.

        ``r`` holds ``X, Y, dX, dY, d2X, d2Y, speed2, Fp`` (expressions, or the program's symbols).
        """
        d = self.s
        speed2 = _max(r["speed2"], sp.Float(self.speed_floor))
        turn = (r["dX"] * r["d2Y"] - r["dY"] * r["d2X"]) / speed2
        w_dot = sym.v_g * (r["dX"] * sp.cos(sym.chi) + r["dY"] * sp.sin(sym.chi)) / _max(r["Fp"], sp.Float(EVOLUTE_DELTA) * speed2)
        return {
            "e": d * ((sym.x - r["X"]) * r["dY"] - (sym.y - r["Y"]) * r["dX"]) / sp.sqrt(speed2),
            "chi_t": sp.atan2(d * r["dY"], d * r["dX"]),
            "chi_t_dot": turn * w_dot,
            "evolute": _lt(r["Fp"] / speed2, sp.Float(EVOLUTE_DELTA)),
        }

    @cached_property
    def _symbolic_map(self) -> dict[str, sp.Basic]:
        """The error map as expressions in x, y, chi, v_g and the symbol ``w_star`` (for the derivation's terms)."""
        r = dict(self.at(W_STAR))
        r["speed2"] = r["dX"] ** 2 + r["dY"] ** 2
        r["Fp"] = r["speed2"] + (r["X"] - sym.x) * r["d2X"] + (r["Y"] - sym.y) * r["d2Y"]
        return self.error_map(r)

    @cached_property
    def phi(self) -> sp.Expr:
        raise AttributeError("a parametric curve has no level-set function phi")

    @cached_property
    def e(self) -> sp.Expr:
        return self._symbolic_map["e"]

    @cached_property
    def chi_t(self) -> sp.Expr:
        return self._symbolic_map["chi_t"]

    @cached_property
    def grad_norm(self) -> sp.Expr:
        """``|grad e| = 1``: the closest-point error is a distance."""
        return sp.Integer(1)

    def e_dot_closed(self, chi_t: sp.Expr, grad_norm: sp.Expr) -> sp.Expr:
        return sym.v_g * sp.sin(chi_t - sym.chi)

    @cached_property
    def chi_t_dot(self) -> sp.Expr:
        return self._symbolic_map["chi_t_dot"]

    def steps(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Projection steps, then ``e, chi_t, grad_norm, evolute, guard, chi_t_dot, e_dot`` at ``w_star``."""
        inside = GUARD > sp.Rational(1, 2)
        local_steps, local = self.local_steps(W_STAR, "s")
        terms = self.error_map(local)
        return (
            self.projection_steps()
            + local_steps
            + [
                (PATH_ERROR, terms["e"]),
                (CHI_T, terms["chi_t"]),
                (GRAD, self.grad_norm),
                (EVOLUTE, sp.Piecewise((sp.Float(1.0), terms["evolute"]), (sp.Float(0.0), True))),
                (GUARD, EVOLUTE),
                (CHI_T_DOT, sp.Piecewise((sp.Integer(0), inside), (terms["chi_t_dot"], True))),
                (E_DOT, self.e_dot_closed(CHI_T, GRAD)),
            ]
        )

    def apply_guard(self, steps: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
        return hold_course(steps, GUARD)

    def extra_outputs(self) -> tuple[str, ...]:
        return PARAMETRIC_OUTPUTS

    def closest_symbols(self) -> dict[str, sp.Symbol]:
        """The symbols :meth:`steps` assigns for the curve at ``w_star``: ``X, Y, dX, dY, d2X, d2Y, speed2, F, Fp``.

        Laws that need the closest point itself (NPFG, L1) build on these instead of projecting again.
        """
        return {key: _sym(f"s_{key}") for key in ("X", "Y", "dX", "dY", "d2X", "d2Y", "speed2", "F", "Fp")}

    @cached_property
    def speed_range(self) -> tuple[float, float]:
        """``(min, max)`` of ``|r'|`` over 2001 samples of the domain (m per unit of t)."""
        w = np.linspace(self.lo, self.hi, 2001)
        v = load_function(self.derivatives, (sym.t,))(w)
        speed = np.hypot(np.broadcast_to(v["dX"], w.shape), np.broadcast_to(v["dY"], w.shape))
        return float(np.min(speed)), float(np.max(speed))


def closest_parameter(spec: PathSpec, x: Any, y: Any) -> np.ndarray | float:
    """The parameter of the closest of the curve's 4000 trace samples to ``(x, y)``.

    The caller-side start of the ``w`` state (a dense global search; the program refines it).

    Parameters
    ----------
    spec
        A parametric curve.
    x, y
        The points (m; scalars or arrays that broadcast).

    Returns
    -------
    float or numpy.ndarray
        The sample's parameter, a float for scalar ``x`` and ``y``.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]")
    >>> round(closest_parameter(circle, 0.0, 60.0), 6)
    1.570796
    """
    trace: ParametricTrace = spec.trace or trace_parametric(*spec.curve, *spec.domain)  # type: ignore[misc]
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    shape = np.broadcast(xs, ys).shape
    px, py = np.broadcast_to(xs, shape).ravel(), np.broadcast_to(ys, shape).ravel()
    out = np.empty(px.shape)
    pts = trace.points
    for start in range(0, px.size, 256):
        sl = slice(start, start + 256)
        d2 = (pts[None, :, 0] - px[sl, None]) ** 2 + (pts[None, :, 1] - py[sl, None]) ** 2
        out[sl] = trace.w[np.argmin(d2, axis=1)]
    return float(out[0]) if shape == () else out.reshape(shape)


#: Newton steps of :func:`project_points` after the dense global search.
PROJECT_NEWTON_STEPS = 6


def project_points(spec: PathSpec, x: Any, y: Any) -> np.ndarray:
    """The true closest parameter ``w*`` of each point: the dense 4000-sample search, then Newton steps.

    The steps are the generated code's own (:meth:`ParametricGeometry.newton_step`, loaded once), so the
    caller side (the optimal-control problem's curve parameters, the verification samples) and the
    generated projection are one piece of machinery.

    Parameters
    ----------
    spec
        A parametric curve.
    x, y
        The points (m; arrays that broadcast).

    Returns
    -------
    numpy.ndarray
        ``w*`` of each point.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]")
    >>> project_points(circle, np.array([60.0, 0.0]), np.array([0.0, -70.0])).round(6)
    array([0.      , 4.712389])
    """
    geom = ParametricGeometry(spec)
    step = geom.newton_function()
    xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    w = np.asarray(closest_parameter(spec, xs, ys), dtype=float).reshape(xs.shape)
    for _ in range(PROJECT_NEWTON_STEPS):
        w = np.broadcast_to(np.asarray(step(xs, ys, w)["w_next"], dtype=float), xs.shape)
    return np.array(w)


def unwrap_parameter(spec: PathSpec, w: np.ndarray) -> np.ndarray:
    """A sequence of parameters made continuous (steps of less than half a period) on a closed curve.

    Parameters
    ----------
    spec
        A parametric curve (an open one is returned unchanged).
    w
        Parameters in order (a trajectory's).

    Returns
    -------
    numpy.ndarray
        The parameters, with whole periods added where the sequence wraps.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]")
    >>> unwrap_parameter(circle, np.array([6.2, 0.05])).round(4)
    array([6.2   , 6.3332])
    """
    w = np.asarray(w, dtype=float)
    if not spec.closed:
        return w
    span = float(spec.domain[1] - spec.domain[0])  # type: ignore[index]
    return np.unwrap(w, period=span)


def node_expressions(geom: ParametricGeometry) -> dict[str, sp.Expr]:
    """The closest-point terms as expressions in x, y and the symbol ``w_star`` (the optimal-control node terms).

    Parameters
    ----------
    geom
        The curve's geometry.

    Returns
    -------
    dict
        ``e`` and ``chi_t``, the program's (:meth:`ParametricGeometry.error_map`); ``residual``, the
        orthogonality condition written in metres, ``F/|r'| = (r - p)·r'/|r'|`` (zero at a closest point);
        and ``fp_ratio``, ``F'/|r'|² = 1 - kappa e`` (positive at a local minimum of the distance; the
        evolute is where it vanishes).

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]")
    >>> sorted(node_expressions(geometry(circle)))
    ['chi_t', 'e', 'fp_ratio', 'residual']
    """
    r = geom.at(W_STAR)
    speed2 = r["dX"] ** 2 + r["dY"] ** 2
    dxp, dyp = r["X"] - sym.x, r["Y"] - sym.y
    return {
        "e": geom.e,
        "chi_t": geom.chi_t,
        "residual": (dxp * r["dX"] + dyp * r["dY"]) / sp.sqrt(speed2),
        "fp_ratio": (speed2 + dxp * r["d2X"] + dyp * r["d2Y"]) / speed2,
    }


__all__ = [
    "PARAMETRIC_OUTPUTS",
    "W_PREV",
    "W_STAR",
    "ParametricGeometry",
    "closest_parameter",
    "node_expressions",
    "project_points",
    "unwrap_parameter",
]
