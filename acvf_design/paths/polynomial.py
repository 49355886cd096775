"""Critical points of a polynomial phi by exact elimination (python-flint), within a size budget.

The critical points are the common real zeros of ``phi_x`` and ``phi_y``. Instead of ``sympy.solve``
(radical formulas: seconds to hours even for a cubic, and it cannot be interrupted) this module works
with exact rationals in FLINT, where every step is a bounded polynomial-time computation:

1. ``g = gcd(phi_x, phi_y)``: a non-constant ``g`` is a curve of critical points (non-isolated);
   dividing it out leaves ``a = phi_x / g``, ``b = phi_y / g`` with finitely many common zeros.
2. The resultants ``res_y(a, b)`` (in x) and ``res_x(a, b)`` (in y) vanish at the x and y coordinates
   of those zeros; their real roots come from FLINT's isolated complex roots (exact where rational).
3. Each pair (x_i, y_j) where ``a`` and ``b`` vanish is a critical point: checked exactly for rational
   pairs, and for the others to rounding relative to the size of the polynomials' terms after a Newton
   polish.

**Budget.** The number of common zeros is at most the Bezout number ``deg a * deg b``; above
:data:`MAX_BEZOUT` (or a phi of total degree above :data:`MAX_DEGREE`, checked before anything is
expanded) the exact route is skipped and the caller falls back to the seeded numeric search, saying
so. A size budget rather than a clock: it holds in any thread or process, cannot be cut off in the
middle of a C call, and gives the same answer on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from acvf_design import symbols as S

#: Largest total degree of phi tried exactly (a bound computed from the tree, before any expansion).
MAX_DEGREE = 24
#: Largest Bezout number ``deg a * deg b`` of the reduced gradient system solved exactly.
MAX_BEZOUT = 144
#: Relative residual (vs the sum of the terms' magnitudes) accepted for a polished irrational pair.
PAIR_TOLERANCE = 1e-10


@dataclass(frozen=True)
class PolynomialCriticalSet:
    """The critical set of a polynomial phi.

    Attributes
    ----------
    points
        Isolated critical points ``(x, y)`` (real; exact where rational).
    families
        Non-isolated critical sets: the real curves ``g = 0`` of the square-free factors of
        ``gcd(phi_x, phi_y)``, as SymPy expressions in x and y.
    """

    points: tuple[tuple[float, float], ...]
    families: tuple[sp.Expr, ...]


def degree_bound(expr: sp.Expr) -> float:
    """An upper bound on the total degree of a polynomial ``expr`` in x and y, read from its tree (no expansion)."""
    if expr.is_Symbol:
        return 1.0
    if expr.is_Number or not expr.free_symbols:
        return 0.0
    if expr.is_Add:
        return max(degree_bound(a) for a in expr.args)
    if expr.is_Mul:
        return sum(degree_bound(a) for a in expr.args)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
        return float(expr.exp) * degree_bound(expr.base)
    return math.inf


def _flint() -> object | None:
    try:
        import flint
    except ImportError:  # pragma: no cover - a core dependency
        return None
    return flint if hasattr(flint, "fmpq_mpoly_ctx") else None


def _to_flint(flint: object, ctx: object, poly: sp.Poly) -> object:
    terms = {monom: flint.fmpq(int(c.p), int(c.q)) for monom, c in poly.terms()}  # type: ignore[attr-defined]
    return ctx.from_dict(terms)  # type: ignore[attr-defined]


def _to_sympy(p: object) -> sp.Expr:
    return sp.Add(*[sp.Rational(int(c.p), int(c.q)) * S.x**i * S.y**j for (i, j), c in p.to_dict().items()])  # type: ignore[attr-defined]


class _Float:
    """A flint polynomial as float monomials (scaled to a largest coefficient of 1), with its partial derivatives."""

    def __init__(self, p: object) -> None:
        items = list(p.to_dict().items())  # type: ignore[attr-defined]
        big = max(abs(c) for _, c in items) if items else 1
        self.i = np.array([m[0] for m, _ in items], dtype=float)
        self.j = np.array([m[1] for m, _ in items], dtype=float)
        self.c = np.array([float(c / big) for _, c in items], dtype=float)

    def value_and_size(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with np.errstate(all="ignore"):
            terms = self.c * np.power.outer(x, self.i) * np.power.outer(y, self.j)
        return terms.sum(axis=-1), np.abs(terms).sum(axis=-1)

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        with np.errstate(all="ignore"):
            gx = np.sum(self.c * self.i * np.power(x, np.maximum(self.i - 1, 0)) * np.power(y, self.j))
            gy = np.sum(self.c * self.j * np.power(x, self.i) * np.power(y, np.maximum(self.j - 1, 0)))
        return float(gx), float(gy)


def _real_roots(flint: object, r: object, var: int) -> list[object]:
    """Real roots of the univariate resultant ``r`` (a flint mpoly in one variable): fmpq where rational, else float."""
    items = r.to_dict()  # type: ignore[attr-defined]
    degree = max((m[var] for m in items), default=0)
    coeffs = [flint.fmpq(0)] * (degree + 1)  # type: ignore[attr-defined]
    for monom, c in items.items():
        coeffs[monom[var]] = c
    q = flint.fmpq_poly(coeffs)  # type: ignore[attr-defined]
    if q.degree() <= 0:
        return []
    roots: list[object] = []
    rest = q
    for value, _mult in q.roots():
        roots.append(value)
        while rest.degree() > 0 and rest(value) == 0:
            rest = rest // flint.fmpq_poly([-value, 1])  # type: ignore[attr-defined]
    if rest.degree() > 0:
        for z, _mult in rest.complex_roots():
            if z.imag.contains(0):
                roots.append(float(z.real.mid()))
    return roots


def polynomial_critical_set(phi: sp.Expr) -> tuple[PolynomialCriticalSet | None, str]:
    """The critical set of a polynomial ``phi`` by exact elimination, or ``(None, why)`` outside the budget."""
    if not phi.is_polynomial(S.x, S.y):
        return None, "phi is not a polynomial"
    flint = _flint()
    if flint is None:
        return None, "python-flint's multivariate polynomials are not available"
    bound = degree_bound(phi)
    if bound > MAX_DEGREE:
        return None, f"phi has degree up to {bound:g}, above the exact-solution budget of {MAX_DEGREE}"
    exact = sp.nsimplify(phi, rational=True)
    poly = sp.Poly(exact, S.x, S.y)
    if not all(c.is_Rational for c in poly.coeffs()):
        return None, "phi has irrational coefficients"
    ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
    p = _to_flint(flint, ctx, poly)
    gx, gy = p.derivative("x"), p.derivative("y")
    if gx.is_zero() and gy.is_zero():
        return PolynomialCriticalSet((), (sp.Integer(0),)), ""
    g = gx.gcd(gy)
    families: list[sp.Expr] = []
    if not g.is_constant():
        _, factors = g.factor_squarefree()
        families = [_to_sympy(f) for f, _ in factors]
    a, b = gx / g if not gx.is_zero() else gx, gy / g if not gy.is_zero() else gy
    if a.is_zero() or b.is_zero() or a.is_constant() or b.is_constant():
        return PolynomialCriticalSet((), tuple(families)), ""
    bezout = a.total_degree() * b.total_degree()
    if bezout > MAX_BEZOUT:
        return None, f"the gradient system has up to {bezout} solutions, above the exact-solution budget of {MAX_BEZOUT}"
    xs = _real_roots(flint, a.resultant(b, "y"), 0)
    ys = _real_roots(flint, a.resultant(b, "x"), 1)
    return PolynomialCriticalSet(tuple(_pairs(a, b, xs, ys)), tuple(families)), ""


def _pairs(a: object, b: object, xs: list[object], ys: list[object]) -> list[tuple[float, float]]:
    """The pairs ``(x_i, y_j)`` that are common zeros of ``a`` and ``b``."""
    fa, fb = _Float(a), _Float(b)
    found: list[tuple[float, float]] = []
    for x0 in xs:
        for y0 in ys:
            exact = not isinstance(x0, float) and not isinstance(y0, float)
            if exact:
                if a(x0, y0) == 0 and b(x0, y0) == 0:  # type: ignore[operator]
                    found.append((float(x0), float(y0)))  # type: ignore[arg-type]
                continue
            p = _polish(fa, fb, float(x0), float(y0))  # type: ignore[arg-type]
            if p is not None:
                found.append(p)
    out: list[tuple[float, float]] = []
    for p in found:
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) > 1e-9 * max(1.0, math.hypot(*p)) for q in out):
            out.append(p)
    return sorted(out)


def _polish(fa: _Float, fb: _Float, x: float, y: float) -> tuple[float, float] | None:
    """A few Newton steps on ``a = b = 0`` from ``(x, y)``; the point if the residual is at rounding level, else None."""
    va, sa = fa.value_and_size(np.array(x), np.array(y))
    vb, sb = fb.value_and_size(np.array(x), np.array(y))
    if abs(va) > 1e-6 * sa or abs(vb) > 1e-6 * sb:
        return None  # not a pair of the same solution
    for _ in range(4):
        (ax, ay), (bx, by) = fa.gradient(x, y), fb.gradient(x, y)
        det = ax * by - ay * bx
        if not math.isfinite(det) or det == 0:
            break
        dx, dy = (float(va) * by - float(vb) * ay) / det, (ax * float(vb) - bx * float(va)) / det
        if math.hypot(dx, dy) > 1e-6 * max(1.0, math.hypot(x, y)):
            break  # the pair is not that close to a solution: keep it unpolished
        x, y = x - dx, y - dy
        va, sa = fa.value_and_size(np.array(x), np.array(y))
        vb, sb = fb.value_and_size(np.array(x), np.array(y))
    if abs(va) <= PAIR_TOLERANCE * sa and abs(vb) <= PAIR_TOLERANCE * sb:
        return float(x), float(y)
    return None


__all__ = ["MAX_BEZOUT", "MAX_DEGREE", "PolynomialCriticalSet", "degree_bound", "polynomial_critical_set"]
