"""Typed path specs: an explicit path ``y = f(x)``, an implicit curve ``phi(x, y) = 0``, a parametric curve.

Every consumer asks a spec what it needs (its description, its polylines, whether it has a level set
or a closest point, its default horizon) instead of branching on the kind of path. ``kind`` stays as
a label for JSON and text output only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function
from acvf_design.errors import PathDomainError
from acvf_design.paths.critical_points import CriticalPointReport
from acvf_design.paths.language import real_derivative
from acvf_design.paths.tracing import DEFAULT_BOX, ImplicitTrace, ParametricTrace, trace_implicit, trace_parametric
from acvf_design.program import Param

#: Default radius (m) of the course-hold guard around each isolated critical point of an implicit phi.
DEFAULT_GUARD_RADIUS = 2.0


@dataclass(frozen=True)
class CurveOptions:
    """Options of an implicit curve beyond its text.

    Attributes
    ----------
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m) for tracing and the critical-point search.
    guard_radius
        Radius (m) of the course-hold guard around each isolated critical point of an implicit phi
        (capped at half the point's distance to the curve).
    v_g_max, omega_max
        Largest ground speed (m/s) and turn-rate limit (rad/s) for the radius around each critical
        point inside which the demanded turn rate exceeds the limit.
    extra
        Further options kept with the curve (none are read by the toolkit itself).

    Examples
    --------
    >>> options = CurveOptions(guard_radius=5.0)
    >>> options.box, options.guard_radius, options.omega_max
    ((-200.0, 200.0, -200.0, 200.0), 5.0, 1.0)
    """

    box: tuple[float, float, float, float] = DEFAULT_BOX
    guard_radius: float = DEFAULT_GUARD_RADIUS
    v_g_max: float = 15.0
    omega_max: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict)


def rotation_word(sign: int, ccw_sign: int, has_rotation: bool) -> str:
    """``counter-clockwise``/``clockwise`` for a sign on a curve, or ``""`` for curves without rotation."""
    if not has_rotation:
        return ""
    return "counter-clockwise" if sign == ccw_sign else "clockwise"


class PathSpec:
    """A checked path: its text, its expression and the direction it is flown (base of the three kinds).

    Attributes
    ----------
    text
        The text the user typed.
    expr
        ``f(x)`` for an explicit path, ``phi`` for an implicit curve, ``Tuple(X, Y)`` for a parametric one.
    phi
        The level-set function ``phi(x, y)`` whose zero set is the path; ``None`` for a parametric curve.
    direction
        ``+1`` or ``-1``: ``s`` (``d`` for a parametric curve).
    error_mode
        ``"raw"`` (``e = s*phi``, the paper's eq. (4)), ``"normalised"`` (``e = s*phi/|grad phi|``) or
        ``"distance"`` (signed distance to the closest point of a parametric curve).

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> spec = parse_path("implicit: x**2 + y**2 - 2500")
    >>> isinstance(spec, PathSpec), spec.kind, spec.is_curve, spec.direction
    (True, 'implicit', True, 1)
    """

    text: str
    direction: int
    error_mode: str

    #: Label of the kind of path, for JSON and text output (never for dispatch).
    kind: ClassVar[str] = ""
    #: True for implicit and parametric curves (flown in a direction, traced in a box).
    is_curve: ClassVar[bool] = False
    #: True where the path is a level set ``phi = 0`` (laws built on phi need it).
    has_level_set: ClassVar[bool] = True
    #: True where the path has a closest-point map (laws that look ahead along the path need it).
    has_closest_point: ClassVar[bool] = True
    #: True where the generated code keeps a caller-owned state (the closest parameter ``w``).
    has_projection_state: ClassVar[bool] = False
    #: True where the tangent course can leave (-pi/2, pi/2), so the desired course is wrapped.
    wraps_course: ClassVar[bool] = True
    #: Default simulated horizon (s): a lap of a curve.
    default_duration_s: ClassVar[float] = 30.0
    #: What the error e measures, in words.
    error_description: ClassVar[str] = ""

    def describe(self) -> str:
        """One line saying what the path is and how it is flown.

        Returns
        -------
        str
            The kind of path, its expression, the direction of travel and the error used.
        """
        raise NotImplementedError

    def polylines(self) -> list[np.ndarray]:
        """The traced curve as closed or open polylines of (x, y) points, for drawing (none for y = f(x)).

        Returns
        -------
        list of numpy.ndarray
            One ``(n, 2)`` array per component (a closed one repeats its first point).
        """
        return []

    def report(self, k: float = 0.12) -> dict[str, Any] | None:
        """JSON-ready facts about a curve (traced shape, critical points, projection state); ``None`` for y = f(x).

        Parameters
        ----------
        k
            Gain of the error map at which the critical points' guard radii are reported.

        Returns
        -------
        dict or None
            The facts, or ``None`` for an explicit path.
        """
        return None

    def report_lines(self) -> list[str]:
        """A few lines for people about a curve (empty for y = f(x)).

        Returns
        -------
        list of str
            The lines.
        """
        return []

    def check_start(self, x: Any) -> None:
        """Raise :class:`~acvf_design.errors.PathDomainError` where the path is undefined at start abscissa ``x``.

        Parameters
        ----------
        x
            Start abscissa (m), a scalar or an array (only explicit paths check it).

        Returns
        -------
        None
        """

    def label(self) -> str:
        """The path as people read it in a one-line summary.

        Returns
        -------
        str
            ``y = TEXT`` for an explicit path, else the text.
        """
        return self.text

    def family_params(self) -> tuple[Param, ...]:
        """The path-family parameters as program parameters (with their defaults); none for a fixed path.

        Returns
        -------
        tuple of Param
            One run-time parameter of the generated code per family parameter.
        """
        return ()


@dataclass(frozen=True)
class ExplicitPath(PathSpec):
    """The explicit path ``y = f(x)``: the level set ``phi = f(x) - y`` flown toward +x with ``s = +1``, raw ``e = phi``.

    Made by :func:`~acvf_design.paths.parse.parse_path`, which checks the text.

    Attributes
    ----------
    text
        The text the user typed.
    f
        ``f(x)``.
    direction
        Always ``+1`` (flown toward +x).
    error_mode
        Always ``"raw"``: ``e = f(x) - y``.
    parameters
        Path-family parameters ``((name, default), ...)``: symbols of ``f`` besides ``x`` (empty for a fixed path).

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> spec = parse_path("A*sin(0.05*x)", path_params={"A": 10})
    >>> spec.f, spec.parameters
    (A*sin(0.05*x), (('A', 10.0),))
    >>> float(spec.evaluate(0.0)["df"])
    0.5
    """

    text: str
    f: sp.Expr
    direction: int = 1
    error_mode: str = "raw"
    parameters: tuple[tuple[str, float], ...] = ()

    kind: ClassVar[str] = "explicit"
    wraps_course: ClassVar[bool] = False
    default_duration_s: ClassVar[float] = 15.0
    error_description: ClassVar[str] = "explicit error f(x) - y"

    @property
    def expr(self) -> sp.Expr:
        return self.f

    @property
    def phi(self) -> sp.Expr:
        return self.f - sym.y

    @cached_property
    def df(self) -> sp.Expr:
        """f'(x)."""
        return real_derivative(self.f, sym.x)

    @cached_property
    def d2f(self) -> sp.Expr:
        """f''(x)."""
        return real_derivative(self.df, sym.x)

    @cached_property
    def at_defaults(self) -> dict[sp.Symbol, sp.Float]:
        """The substitution of every family parameter by its default (empty for a fixed path)."""
        return {sp.Symbol(name, real=True): sp.Float(value) for name, value in self.parameters}

    @cached_property
    def _numeric(self) -> Callable[..., dict[str, np.ndarray]]:
        # a family is checked at its defaults (the generated code takes the parameters at run time)
        exprs = {"f": self.f, "df": self.df, "d2f": self.d2f}
        return load_function({key: expr.xreplace(self.at_defaults) for key, expr in exprs.items()}, (sym.x,))

    def evaluate(self, x: Any) -> dict[str, np.ndarray]:
        """f, f' and f'' at ``x`` (scalar or array), family parameters at their defaults.

        Parameters
        ----------
        x
            Abscissa (m), a scalar or an array.

        Returns
        -------
        dict of str to numpy.ndarray
            ``{"f": ..., "df": ..., "d2f": ...}``, each shaped like ``x``.

        Raises
        ------
        PathDomainError
            Where any of them is undefined or not finite, naming the first such x.
        """
        xs = np.asarray(x, dtype=float)
        values = {key: np.broadcast_to(np.asarray(val, dtype=float), xs.shape) for key, val in self._numeric(xs).items()}
        bad = ~(np.isfinite(values["f"]) & np.isfinite(values["df"]) & np.isfinite(values["d2f"]))
        if np.any(bad):
            where = float(np.ravel(np.broadcast_to(xs, bad.shape))[np.argmax(np.ravel(bad))])
            raise PathDomainError(f"path '{self.text}' is undefined or not finite at x = {where:g}")
        return values

    def check_start(self, x: Any) -> None:
        self.evaluate(x)

    def family_params(self) -> tuple[Param, ...]:
        return tuple(
            Param(name, value, f"path-family parameter {name} of y = {self.f}", "the path text (--path-param)", constraint="real")
            for name, value in self.parameters
        )

    def describe(self) -> str:
        family = ""
        if self.parameters:
            values = ", ".join(f"{name} = {value!r}" for name, value in self.parameters)
            family = f"; a family with run-time parameters {values} (defaults; domain checks run at the defaults)"
        return f"explicit path y = {self.f}, flown toward +x (s = +1), raw error e = f(x) - y{family}"

    def label(self) -> str:
        return f"y = {self.text}"


@dataclass(frozen=True)
class ImplicitCurve(PathSpec):
    """The implicit curve ``phi(x, y) = 0``, flown with direction ``s``, traced and checked for critical points.

    Made by :func:`~acvf_design.paths.parse.parse_path` from ``"implicit: PHI"``, which traces it and
    finds its critical points.

    Attributes
    ----------
    text
        The text the user typed.
    phi
        ``phi(x, y)``.
    direction
        ``s``: ``+1`` flies with ``phi < 0`` on the left, ``-1`` the other way.
    error_mode
        ``"normalised"`` (``e = s*phi/|grad phi|``, default) or ``"raw"`` (``e = s*phi``).
    trace
        The traced zero contour in the mission box.
    critical
        The critical points of phi, classified, with their guard radii.
    options
        The mission box and guard options it was built with.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> circle = parse_path("implicit: x**2 + y**2 - 2500", direction="cw")
    >>> circle.direction, circle.error_mode, circle.trace.is_closed
    (-1, 'normalised', True)
    """

    text: str
    phi: sp.Expr
    direction: int = 1
    error_mode: str = "normalised"
    trace: ImplicitTrace | None = field(default=None, compare=False, hash=False, repr=False)
    critical: CriticalPointReport | None = field(default=None, compare=False, hash=False, repr=False)
    options: CurveOptions | None = field(default=None, compare=False, hash=False, repr=False)

    kind: ClassVar[str] = "implicit"
    is_curve: ClassVar[bool] = True
    has_closest_point: ClassVar[bool] = False
    error_description: ClassVar[str] = "normalised implicit error s*phi/|grad phi| (first-order distance)"

    @property
    def expr(self) -> sp.Expr:
        return self.phi

    def _trace(self) -> ImplicitTrace:
        return self.trace or trace_implicit(self.phi, DEFAULT_BOX)

    def polylines(self) -> list[np.ndarray]:
        trace = self._trace()
        return [np.vstack([c, c[:1]]) if closed else c for c, closed in zip(trace.components, trace.closed, strict=True)]

    def describe(self) -> str:
        trace = self._trace()
        s = self.direction
        left, right = ("phi<0", "phi>0") if s > 0 else ("phi>0", "phi<0")
        word = rotation_word(s, trace.ccw_sign, trace.has_rotation)
        sense = word if word else "open curve (no rotation sense), along " + ("(-phi_y, phi_x)" if s > 0 else "(phi_y, -phi_x)")
        shape = "closed" if trace.is_closed else ("partly closed" if trace.has_rotation else "open within the mission box")
        error = "e = s*phi/|grad phi| (normalised: the first-order distance, m)" if self.error_mode == "normalised" else "e = s*phi (raw)"
        return f"implicit curve phi = {self.phi} = 0 ({shape}); s={s:+d}: {sense}, {left} on the left, e>0 on the right ({right}); {error}"

    def report(self, k: float = 0.12) -> dict[str, Any] | None:
        return {
            "kind": "implicit",
            "s": self.direction,
            "error_mode": self.error_mode,
            "trace": self.trace.to_dict() if self.trace is not None else None,
            "critical_points": self.critical.to_dict(k) if self.critical is not None else None,
            "guard": {
                "radius_m": self.options.guard_radius if self.options is not None else DEFAULT_GUARD_RADIUS,
                "rule": "course held (omega = 0, chi_c = chi) within guard radius of each isolated critical point, "
                "and wherever |grad phi| < 1e-3 of its minimum on the curve; output 'guard' = 1 there",
            },
        }

    def report_lines(self) -> list[str]:
        return self.critical.summary().splitlines() if self.critical is not None else []


@dataclass(frozen=True)
class ParametricCurve(PathSpec):
    """The parametric curve ``(X(t), Y(t))``, ``t`` in ``domain``, flown with direction ``d`` (closest-point error).

    Made by :func:`~acvf_design.paths.parse.parse_path` from ``"parametric: X, Y; t in [A, B]"``.

    Attributes
    ----------
    text
        The text the user typed.
    curve
        ``(X(t), Y(t))``.
    domain
        ``(A, B)``, the range of ``t``.
    direction
        ``d``: ``+1`` flies toward increasing ``t``, ``-1`` toward decreasing ``t``.
    closed
        Whether the curve ends where it starts (then ``t`` wraps).
    error_mode
        Always ``"distance"``: the signed distance to the closest point.
    trace
        Samples of the curve, its length, curvature and self-intersections.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> lemniscate = parse_path("parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]")
    >>> lemniscate.closed, lemniscate.has_projection_state
    (True, True)
    """

    text: str
    curve: tuple[sp.Expr, sp.Expr]
    domain: tuple[float, float]
    direction: int = 1
    closed: bool = False
    error_mode: str = "distance"
    trace: ParametricTrace | None = field(default=None, compare=False, hash=False, repr=False)

    kind: ClassVar[str] = "parametric"
    is_curve: ClassVar[bool] = True
    has_level_set: ClassVar[bool] = False
    has_projection_state: ClassVar[bool] = True
    error_description: ClassVar[str] = "signed distance to the closest point"

    @property
    def expr(self) -> sp.Expr:
        return sp.Tuple(*self.curve)

    @property
    def phi(self) -> None:
        return None

    def _trace(self) -> ParametricTrace:
        return self.trace or trace_parametric(*self.curve, *self.domain)

    def polylines(self) -> list[np.ndarray]:
        trace = self._trace()
        pts = trace.points
        return [np.vstack([pts, pts[:1]]) if trace.closed else pts]

    def describe(self) -> str:
        ptrace = self._trace()
        d = self.direction
        word = rotation_word(d, ptrace.ccw_sign, ptrace.has_rotation)
        t_sense = "increasing t" if d > 0 else "decreasing t"
        if word:
            sense = f"{word} ({t_sense})"
        elif ptrace.closed:
            sense = f"{t_sense} (closed with no net rotation: the lobes turn opposite ways)"
        else:
            sense = f"{t_sense} (open curve)"
        lo, hi = self.domain
        shape = "closed" if ptrace.closed else "open"
        return (
            f"parametric curve (X, Y) = ({self.curve[0]}, {self.curve[1]}), t in [{lo:g}, {hi:g}] ({shape}); "
            f"d={d:+d}: {sense}, e>0 on the right; e = signed distance to the closest point (m); "
            "caller-owned state w: pass w_prev = the last w_star"
        )

    def report(self, k: float = 0.12) -> dict[str, Any] | None:
        return {
            "kind": "parametric",
            "d": self.direction,
            "domain": list(self.domain),
            "trace": self._trace().to_dict(),
            "state": "caller-owned: input w_prev (the last w_star), output w_star",
            "flags": ["guard", "evolute", "reseeded", "jump"],
        }

    def report_lines(self) -> list[str]:
        t = self._trace()
        crossings = f"{len(t.self_intersections)} self-intersection(s)" if t.self_intersections else "no self-intersection"
        rho = f"{t.min_radius_of_curvature:.4g} m" if math.isfinite(t.min_radius_of_curvature) else "inf"
        return [
            f"parametric curve: {'closed' if t.closed else 'open'}, length {t.length:.4g} m, {crossings}, min radius of curvature 1/kappa_max = {rho}",
            "  generated code keeps caller-owned state: pass w_prev = the last w_star (any value on the first call)",
        ]


def flag_summary(history: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """What a run's curve flags say (``None`` when the law returned none): guard time, reseeds, jumps, evolute.

    Parameters
    ----------
    history
        A :class:`~acvf_design.sim.simulate.SimResult` history (one sample per accepted step): ``"t"``
        (s) and the flag outputs ``"guard"`` and, for a parametric curve, ``"evolute"``,
        ``"reseeded"`` and ``"jump"`` (1 where set).

    Returns
    -------
    dict or None
        ``guard_at_start``, ``guard_samples``, ``time_in_guard_s`` (samples times the first time step),
        ``last_guard_time_s`` (``None`` when never in the guard) and ``<flag>_samples`` for each other
        flag (the first sample left out: it warm-starts from the seed); ``None`` without a ``"guard"``.

    Examples
    --------
    >>> import numpy as np
    >>> history = {"t": np.array([0.0, 0.1, 0.2, 0.3]), "guard": np.array([1.0, 1.0, 0.0, 0.0])}
    >>> flag_summary(history)
    {'guard_at_start': True, 'guard_samples': 2, 'time_in_guard_s': 0.2, 'last_guard_time_s': 0.1}
    >>> flag_summary({"t": np.array([0.0])}) is None
    True
    """
    if "guard" not in history:
        return None
    t = np.asarray(history["t"], dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    guard = np.asarray(history["guard"]) > 0.5
    out: dict[str, Any] = {
        "guard_at_start": bool(guard[0]),
        "guard_samples": int(np.sum(guard)),
        "time_in_guard_s": float(np.sum(guard) * dt),
        "last_guard_time_s": float(t[np.flatnonzero(guard)[-1]]) if np.any(guard) else None,
    }
    for key in ("evolute", "reseeded", "jump"):
        if key in history:
            flags = np.asarray(history[key]) > 0.5
            out[f"{key}_samples"] = int(np.sum(flags[1:]))  # the first sample warm-starts from the seed
    return out


__all__ = [
    "DEFAULT_GUARD_RADIUS",
    "CurveOptions",
    "ExplicitPath",
    "ImplicitCurve",
    "ParametricCurve",
    "PathSpec",
    "flag_summary",
]
