"""Where an explicit path y = f(x) can be flown: poles, undefined regions and unflyable derivatives over an x-range.

:func:`check_defined` is called before anything is simulated or verified over a range of x (a run
checks the range it can reach, ``start x ± (v_a + v_w) * duration``). It refuses, naming x, where f,
f' or f'' is

- **undefined or not finite**: found symbolically where the path allows it -- the real roots of every
  polynomial denominator, log or sqrt argument, ``cos`` under ``tan`` and ``1 - u²`` under
  ``asin``/``acos`` (exact, by python-flint, for polynomials of degree up to
  :data:`MAX_SYMBOLIC_DEGREE`; a bounded tree walk, not ``sympy.singularities``, which calls
  ``solveset`` and can run for ever) -- and numerically everywhere: f, f', f'' on a grid of
  :data:`SAMPLES` points, plus a pole search between neighbours whose values disagree with their
  slopes (a sign change across a pole), refined by a bounded maximisation of ``|f'|`` or ``|f''|``;
- **too steep or too sharply bent to be a path**: ``|f'| > MAX_SLOPE`` (the error e = f(x) - y is a
  vertical offset: at that slope a millimetre sideways is a kilometre of error) or ``|f''| >
  MAX_SECOND_DERIVATIVE`` (the path leaves its tangent by 1 m within ~1.4 mm: no vehicle resolves
  it; ``sin(1e99*x)`` is an example). Such a path is written as an ``implicit:`` or ``parametric:``
  curve or not at all.

Curves (implicit and parametric) are checked where they are traced; this function accepts them and
does nothing.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.paths.critical_points import degree_bound
from acvf_design.paths.specs import ExplicitPath, PathSpec

#: Samples of f, f', f'' over the checked range.
SAMPLES = 20_001
#: Largest |f'| accepted (a slope of 1e6: the path is vertical to within a micro-radian).
MAX_SLOPE = 1e6
#: Largest |f''| accepted (1/m).
MAX_SECOND_DERIVATIVE = 1e6
#: Highest polynomial degree whose real roots are found exactly.
MAX_SYMBOLIC_DEGREE = 60
#: Most suspected poles refined numerically.
MAX_REFINED = 64


@dataclass(frozen=True)
class UndefinedRegions:
    """Where over a checked x-range an explicit path cannot be flown.

    Attributes
    ----------
    lo, hi
        The range checked (m).
    intervals
        Sorted, disjoint ``(x_a, x_b, message)``: each a one-line reason naming x (points are
        intervals of zero width, widened to the sample spacing around them).

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> regions = undefined_regions(parse_path("1/x"), -10, 10)
    >>> bool(regions), len(regions.intervals)
    (True, 1)
    >>> regions.crossed(-5, -1) is None, regions.crossed(-1, 1) == regions.first()
    (True, True)
    """

    lo: float
    hi: float
    intervals: tuple[tuple[float, float, str], ...] = ()

    def __bool__(self) -> bool:
        return bool(self.intervals)

    def first(self) -> str | None:
        """The message of the leftmost region, or None when the range is clean."""
        return self.intervals[0][2] if self.intervals else None

    def crossed(self, x_from: float, x_to: float) -> str | None:
        """The message of the first region that the segment from ``x_from`` to ``x_to`` touches, or None."""
        a, b = (x_from, x_to) if x_from <= x_to else (x_to, x_from)
        if not self.intervals or b < self.intervals[0][0] or a > self.intervals[-1][1]:
            return None
        k = bisect.bisect_right(self._ends, a)
        if k < len(self.intervals) and self.intervals[k][0] <= b:
            return self.intervals[k][2]
        return None

    @property
    def _ends(self) -> list[float]:
        return [iv[1] for iv in self.intervals]


def check_defined(spec: PathSpec, x_lo: float, x_hi: float) -> None:
    """Refuse an explicit path that is undefined, not finite, too steep or too sharply bent somewhere in ``[x_lo, x_hi]``.

    Parameters
    ----------
    spec
        The path; curves (implicit, parametric) are accepted as they are.
    x_lo, x_hi
        The x-range (m) a run or a verification box covers (either order).

    Raises
    ------
    PathDomainError
        Naming the first x where the path fails, what fails there, and the range checked.
    ParameterError
        If the range is not two finite numbers.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> check_defined(parse_path("0.008*x**2"), -100, 100)
    >>> check_defined(parse_path("log(x)"), -5, 5)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathDomainError: path 'log(x)' is undefined or not finite at x = 0 (a singular point), within x in [-5, 5]
    """
    message = undefined_regions(spec, x_lo, x_hi).first()
    if message is not None:
        raise PathDomainError(message)


def undefined_regions(spec: PathSpec, x_lo: float, x_hi: float, *, context: str = "") -> UndefinedRegions:
    """Every region of ``[x_lo, x_hi]`` where the explicit path ``spec`` cannot be flown (empty for curves).

    The range is sampled (:data:`SAMPLES` points) and searched for singular points and poles; a path is
    refused where f, f' or f'' is undefined or not finite, or beyond :data:`MAX_SLOPE` or
    :data:`MAX_SECOND_DERIVATIVE`. A path family is checked at its parameters' defaults.

    Parameters
    ----------
    spec
        The path; curves (implicit, parametric) have no such regions.
    x_lo, x_hi
        The x-range (m) to check (either order).
    context
        Words that end each message: "within x in [lo, hi] {context}" (e.g. "that the run can reach").

    Returns
    -------
    UndefinedRegions
        The regions, sorted and merged (empty, and false, where the path can be flown everywhere).

    Raises
    ------
    ParameterError
        If the range is not two finite numbers.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> bool(undefined_regions(parse_path("0.008*x**2"), -100, 100))
    False
    >>> undefined_regions(parse_path("1/x"), -10, 10, context="that the run can reach").first()
    "path '1/x' is undefined or not finite at x = 0 (a singular point), within x in [-10, 10] that the run can reach"
    """
    lo, hi = sorted((float(x_lo), float(x_hi)))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(f"the x-range to check must be finite, got [{x_lo}, {x_hi}]")
    if not isinstance(spec, ExplicitPath):
        return UndefinedRegions(lo, hi)
    # a family (A*sin(w*x)) is checked at its parameters' defaults
    f, df, d2f = (expr.xreplace(spec.at_defaults) for expr in (spec.f, spec.df, spec.d2f))
    fn = load_function({"f": f, "df": df, "d2f": d2f}, (sym.x,))
    where = f"within x in [{lo:.6g}, {hi:.6g}]" + (f" {context}" if context else "")
    if spec.parameters:
        where += " (path parameters at their defaults)"
    xs = np.linspace(lo, hi, SAMPLES) if hi > lo else np.array([lo])
    spacing = float(xs[1] - xs[0]) if xs.size > 1 else 0.0
    found: list[tuple[float, float, str]] = []
    for x0 in _symbolic_candidates(f, lo, hi):
        # the singular point itself, and just beside it (where the floats may still be finite)
        near = np.array([x0, math.nextafter(x0, -math.inf), math.nextafter(x0, math.inf)])
        failures = _failures(spec, fn, near, where, "a singular point", shown=x0)
        if failures:
            found.append((x0 - spacing, x0 + spacing, failures[0][1]))
    values = _evaluate(fn, xs)
    bad = _bad(values)
    for i in np.flatnonzero(bad):
        x = float(xs[i])
        found.append((x - spacing, x + spacing, _message(spec, values, i, x, where, "")))
    for a, b, key in _suspects(xs, values):
        x = _refine(fn, a, b, key)
        v = _evaluate(fn, np.array([a, x, b]))[key]
        # a pole: |f'| (or |f''|) far above its values at the neighbouring samples, not just a fast wiggle
        pole = not math.isfinite(v[1]) or abs(v[1]) > 100.0 * max(abs(v[0]), abs(v[2]))
        found += [(a, b, m) for _, m in _failures(spec, fn, np.array([x]), where, "a pole" if pole else "")]
    return UndefinedRegions(lo, hi, _merge(found))


def _merge(found: list[tuple[float, float, str]]) -> tuple[tuple[float, float, str], ...]:
    """Overlapping intervals merged, each keeping the message of a singular point or pole in it, else of its leftmost member."""
    out: list[list] = []
    for a, b, m in sorted(found):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
            if "(a " in m and "(a " not in out[-1][2]:
                out[-1][2] = m
        else:
            out.append([a, b, m])
    return tuple((float(a), float(b), str(m)) for a, b, m in out)


def _evaluate(fn: object, xs: np.ndarray) -> dict[str, np.ndarray]:
    with np.errstate(all="ignore"):
        out = fn(xs)  # type: ignore[operator]
    return {k: np.broadcast_to(np.asarray(v, dtype=float), xs.shape) for k, v in out.items()}


def _bad(v: dict[str, np.ndarray]) -> np.ndarray:
    finite = np.isfinite(v["f"]) & np.isfinite(v["df"]) & np.isfinite(v["d2f"])
    with np.errstate(invalid="ignore"):
        return ~finite | (np.abs(v["df"]) > MAX_SLOPE) | (np.abs(v["d2f"]) > MAX_SECOND_DERIVATIVE)


def _failures(spec: ExplicitPath, fn: object, xs: np.ndarray, where: str, what: str, shown: float | None = None) -> list[tuple[float, str]]:
    v = _evaluate(fn, xs)
    return [(float(xs[i]), _message(spec, v, i, float(xs[i]) if shown is None else shown, where, what)) for i in np.flatnonzero(_bad(v))]


def _message(spec: ExplicitPath, v: dict[str, np.ndarray], i: int, x: float, where: str, what: str) -> str:
    label = f" ({what})" if what else ""
    if not (math.isfinite(v["f"][i]) and math.isfinite(v["df"][i]) and math.isfinite(v["d2f"][i])):
        return f"path '{spec.text}' is undefined or not finite at x = {x:.6g}{label}, {where}"
    if abs(v["df"][i]) > MAX_SLOPE:
        detail = f"slope |f'| = {abs(v['df'][i]):.3g} > {MAX_SLOPE:g}"
    else:
        detail = f"|f''| = {abs(v['d2f'][i]):.3g} /m > {MAX_SECOND_DERIVATIVE:g} /m"
    if what:
        return f"path '{spec.text}' is singular at x = {x:.6g} ({what}: {detail}), {where}; no run can fly through it"
    return (
        f"path '{spec.text}' cannot be flown at x = {x:.6g}{label}: {detail}, {where}; "
        "write a steep or sharply bent path as an 'implicit:' or 'parametric:' curve"
    )


def _suspects(xs: np.ndarray, v: dict[str, np.ndarray]) -> list[tuple[float, float, str]]:
    """Neighbouring samples whose change disagrees in sign with their slopes: a pole of f or f' may lie between."""
    out: list[tuple[float, float, float, str]] = []
    h = np.diff(xs)
    for key, slope, refine in (("f", "df", "df"), ("df", "d2f", "d2f")):
        with np.errstate(all="ignore"):
            change = np.diff(v[key])
            predicted = 0.5 * h * (v[slope][:-1] + v[slope][1:])
            wrong = (np.sign(change) * np.sign(predicted) < 0) & (np.abs(change) > 1e-9 * (np.abs(v[key][:-1]) + np.abs(v[key][1:])))
        for i in np.flatnonzero(wrong):
            out.append((float(abs(change[i] - predicted[i])), float(xs[i]), float(xs[i + 1]), refine))
    out.sort(reverse=True)
    return [(a, b, key) for _, a, b, key in out[:MAX_REFINED]]


def _refine(fn: object, a: float, b: float, key: str) -> float:
    """The x in ``[a, b]`` where ``|key|`` (f' or f'') is largest (bounded Brent search), where a pole would be."""
    from scipy.optimize import minimize_scalar

    def cost(x: float) -> float:
        value = float(_evaluate(fn, np.array([x]))[key][0])
        return -abs(value) if math.isfinite(value) else -math.inf

    res = minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": 1e-12 * max(1.0, abs(a), abs(b))})
    return float(res.x)


# ---------------------------------------------------------------------------------------------------------
# symbolic candidates


def _zero_sets(expr: sp.Expr) -> list[sp.Expr]:
    """Expressions u(x) whose real zeros make ``expr`` or its derivatives undefined (denominators, log/sqrt arguments, ...)."""
    found: list[sp.Expr] = []
    for node in sp.preorder_traversal(expr):
        if node.is_Pow and node.exp.is_Number and (node.exp.is_negative or not node.exp.is_Integer):
            found.append(node.base)
        elif isinstance(node, sp.log):
            found.append(node.args[0])
        elif isinstance(node, sp.tan):
            found.append(sp.cos(node.args[0]))
        elif isinstance(node, (sp.asin, sp.acos)):
            found.append(1 - node.args[0] ** 2)
    return found


def _symbolic_candidates(f: sp.Expr, lo: float, hi: float) -> list[float]:
    """Real roots in ``[lo, hi]`` of the polynomial zero sets of f (exact, python-flint), within a degree budget."""
    out: list[float] = []
    for u in _zero_sets(f):
        if not u.free_symbols or not u.is_polynomial(sym.x) or degree_bound(u) > MAX_SYMBOLIC_DEGREE:
            continue  # the numeric search covers the rest
        out.extend(r for r in _real_roots(u) if lo <= r <= hi)
    return sorted(set(out))


def _real_roots(u: sp.Expr) -> list[float]:
    try:
        import flint
    except ImportError:  # pragma: no cover - a core dependency
        return []
    poly = sp.Poly(sp.nsimplify(u, rational=True), sym.x)
    if not all(c.is_Rational for c in poly.all_coeffs()) or poly.degree() <= 0:
        return []
    q = flint.fmpq_poly([flint.fmpq(int(c.p), int(c.q)) for c in reversed(poly.all_coeffs())])
    return [float(z.real.mid()) for z, _ in q.complex_roots() if z.imag.contains(0)]


__all__ = ["MAX_SECOND_DERIVATIVE", "MAX_SLOPE", "SAMPLES", "UndefinedRegions", "check_defined", "undefined_regions"]
