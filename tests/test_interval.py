"""Interval enclosures (arb balls rounded outward) against 50-digit mpmath values at random points and boxes.

Every enclosure computed on a box must contain the exact value of the function at every point of the
box; the reference values are computed independently with mpmath at 50 significant digits. Boxes are
drawn to touch and straddle branch cuts (atan2 on x <= 0, y = 0) and domain edges (sqrt and log at 0,
asin and acos at ±1, log1p at -1, the poles of tan).
"""

from __future__ import annotations

import math

import mpmath
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sympy.codegen.cfunctions import expm1, log1p

from acvf_design.analysis.branch_and_bound import PROOF_CERTIFIED, PROOF_REFUTED, prove_negative
from acvf_design.analysis.interval import IntervalDomainError, IntervalUnsupported, interval, interval_eval

mpmath.mp.dps = 50
T, X, Y = sp.symbols("t x y", real=True)

#: (SymPy function, 50-digit mpmath reference, domain (lo, hi) with open/closed handled by the draw)
UNARY = {
    "sin": (sp.sin, mpmath.sin, (-50.0, 50.0)),
    "cos": (sp.cos, mpmath.cos, (-50.0, 50.0)),
    "tan": (sp.tan, mpmath.tan, (-4.0, 4.0)),
    "exp": (sp.exp, mpmath.exp, (-40.0, 40.0)),
    "expm1": (expm1, mpmath.expm1, (-40.0, 40.0)),
    "log": (sp.log, mpmath.log, (0.0, 1e6)),
    "log1p": (log1p, mpmath.log1p, (-1.0, 1e6)),
    "sqrt": (sp.sqrt, mpmath.sqrt, (0.0, 1e6)),
    "atan": (sp.atan, mpmath.atan, (-1e6, 1e6)),
    "asin": (sp.asin, mpmath.asin, (-1.0, 1.0)),
    "acos": (sp.acos, mpmath.acos, (-1.0, 1.0)),
    "tanh": (sp.tanh, mpmath.tanh, (-30.0, 30.0)),
    "sinh": (sp.sinh, mpmath.sinh, (-30.0, 30.0)),
    "cosh": (sp.cosh, mpmath.cosh, (-30.0, 30.0)),
    "abs": (sp.Abs, abs, (-10.0, 10.0)),
}


def contains(enclosure, value) -> bool:
    """The float endpoints bracket the 50-digit value (compared exactly, as mpf)."""
    return mpmath.mpf(enclosure.lo) <= value <= mpmath.mpf(enclosure.hi)


def _edge_biased(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in [lo, hi], with the edges themselves and their neighbours drawn often."""
    edges = [lo, hi, math.nextafter(lo, math.inf), math.nextafter(hi, -math.inf), 0.0 if lo < 0 < hi else lo]
    return st.one_of(st.sampled_from(edges), st.floats(lo, hi, allow_nan=False, allow_infinity=False))


@st.composite
def box_and_point(draw, lo: float, hi: float):
    a, b = sorted((draw(_edge_biased(lo, hi)), draw(_edge_biased(lo, hi))))
    if draw(st.booleans()):  # a narrow box as well as a wide one
        b = min(hi, a + draw(st.floats(0.0, 1e-3)))
    frac = draw(st.floats(0.0, 1.0))
    point = min(b, max(a, a + frac * (b - a)))
    return a, b, draw(st.sampled_from([a, b, point]))


@pytest.mark.parametrize("name", sorted(UNARY))
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_every_unary_enclosure_contains_the_50_digit_value(name, data):
    fn, ref, (lo, hi) = UNARY[name]
    a, b, p = data.draw(box_and_point(lo, hi))
    try:
        enclosure = interval_eval(fn(T), {T: interval(a, b)})
    except IntervalDomainError:
        # refusing is sound; it must only happen where the box may leave the domain (or the enclosure overflows)
        at_edge = name in ("log",) and a <= 0 or name == "log1p" and a <= -1 or name == "tan"
        assert at_edge or name in ("exp", "expm1", "sinh", "cosh"), (name, a, b)
        return
    value = ref(mpmath.mpf(p))
    assert contains(enclosure, value), (name, a, b, p, enclosure, value)
    assert enclosure.lo <= enclosure.hi


@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_atan2_encloses_on_boxes_touching_and_straddling_the_cut(data):
    # y drawn with 0 as an edge often: boxes ending exactly on the cut, straddling it, or on it
    ya, yb, yp = data.draw(box_and_point(-3.0, 3.0))
    xa, xb, xp = data.draw(box_and_point(-3.0, 3.0))
    assume(not (xp == 0 and yp == 0))
    enclosure = interval_eval(sp.atan2(Y, X), {Y: interval(ya, yb), X: interval(xa, xb)})
    value = mpmath.atan2(mpmath.mpf(yp), mpmath.mpf(xp))
    assert contains(enclosure, value), (ya, yb, xa, xb, yp, xp, enclosure)
    assert -math.pi - 1e-15 <= enclosure.lo <= enclosure.hi <= math.pi + 1e-15


@settings(max_examples=200, deadline=None)
@given(c0=st.floats(-6.0, 6.0), width=st.floats(0.0, 4.0), frac=st.floats(0.0, 1.0))
def test_the_course_error_wrap_encloses_on_any_interval(c0, width, frac):
    """atan2(sin c, cos c), the wrap of χ − χ_d to (−π, π], encloses its value on every interval of c."""
    c1 = c0 + width
    enclosure = interval_eval(sp.atan2(sp.sin(T), sp.cos(T)), {T: interval(c0, c1)})
    p = c0 + frac * width
    value = mpmath.atan2(mpmath.sin(p), mpmath.cos(p))
    assert contains(enclosure, value) and enclosure.lo <= enclosure.hi


def test_the_atan2_branch_cut_case_is_never_certified():
    """−atan2(y, x) − 1 is +2.14 at (−1, −1e-6): a box with y ending at 0 and x straddling 0 must not be 'certified'."""
    proof = prove_negative(-sp.atan2(Y, X) - 1, [X, Y], [(-2.0, 2.0), (-2.0, 0.0)])
    assert proof.status != PROOF_CERTIFIED
    assert proof.status == PROOF_REFUTED and proof.witness_lower > 0
    wrap = interval_eval(sp.atan2(sp.sin(T), sp.cos(T)), {T: interval(-2.0, 0.0)})
    assert wrap.lo <= -2.0 and wrap.hi >= 0.0  # not the inverted [pi, 0]


@settings(max_examples=200, deadline=None)
@given(
    base=st.floats(-5.0, 5.0),
    width=st.floats(0.0, 3.0),
    n=st.integers(-4, 7),
    frac=st.floats(0.0, 1.0),
)
def test_integer_powers_and_division_enclose(base, width, n, frac):
    a, b = base, base + width
    p = a + frac * width
    try:
        enclosure = interval_eval(T**n, {T: interval(a, b)})
    except IntervalDomainError:
        overflow = any(v != 0 and abs(mpmath.mpf(v) ** n) > 1e308 for v in (a, b))
        assert (n < 0 and a <= 0 <= b) or overflow
        return
    assert contains(enclosure, mpmath.mpf(p) ** n)
    if n % 2 == 0 and n > 0:
        assert enclosure.lo >= 0  # even powers are never negative


@settings(max_examples=200, deadline=None)
@given(a=st.floats(1e-6, 50.0), width=st.floats(0.0, 10.0), frac=st.floats(0.0, 1.0), q=st.sampled_from([3, 5, 7]))
def test_real_powers_enclose(a, width, frac, q):
    b = a + width
    p = a + frac * width
    expr = T ** sp.Rational(2, q) + T ** sp.Float("0.3")
    enclosure = interval_eval(expr, {T: interval(a, b)})
    value = mpmath.mpf(p) ** (mpmath.mpf(2) / q) + mpmath.mpf(p) ** mpmath.mpf(sp.Float("0.3"))
    assert contains(enclosure, value)


@settings(max_examples=150, deadline=None)
@given(x0=st.floats(-150.0, 150.0), e0=st.floats(0.01, 40.0), dx=st.floats(0.0, 5.0), de=st.floats(0.0, 5.0), f=st.floats(0.0, 1.0))
def test_the_manifold_rate_encloses_its_50_digit_value(x0, e0, dx, de, f):
    """Eq. (10) on the sine path, typed here with mpmath: the toolkit's enclosure over a box contains it at a point of the box."""
    from acvf_design import symbols as sym
    from acvf_design.analysis.verify import E_BOX, manifold_expression
    from acvf_design.laws.derive import derive
    from acvf_design.sim.model import Model

    derivation = _DERIVATION.get("d") or _DERIVATION.setdefault("d", derive("10*sin(0.05*x)"))
    expr = _DERIVATION.get("m") or _DERIVATION.setdefault("m", manifold_expression(derivation, Model()))
    consts = {p.symbol: interval(v) for p, v in zip(derivation.analysis.params, (0.12, 1.0, 1.0, 1.0, 1.0), strict=True)}
    box = {sym.x: interval(x0, x0 + dx), E_BOX: interval(e0, e0 + de), **consts}
    enclosure = interval_eval(expr, box)
    x, e = mpmath.mpf(x0) + f * mpmath.mpf(dx), mpmath.mpf(e0) + f * mpmath.mpf(de)
    k, va, vw, psi = mpmath.mpf("0.12"), mpmath.mpf(10), mpmath.mpf(5), mpmath.radians(30)
    slope = mpmath.mpf("0.5") * mpmath.cos(mpmath.mpf("0.05") * x)
    chi_d = mpmath.atan(slope) + mpmath.asin(1 - mpmath.exp(-k * e))
    wx, wy = vw * mpmath.cos(psi), vw * mpmath.sin(psi)
    cross = wx * mpmath.sin(chi_d) - wy * mpmath.cos(chi_d)
    v_g = wx * mpmath.cos(chi_d) + wy * mpmath.sin(chi_d) + mpmath.sqrt(va**2 - cross**2)
    value = -e * v_g * mpmath.sqrt(1 + slope**2) * (1 - mpmath.exp(-k * e))
    # the toolkit's wind is from floats (cos/sin of radians(30) rounded): allow that input rounding, nothing more
    assert mpmath.mpf(enclosure.lo) - 1e-12 * abs(value) <= value <= mpmath.mpf(enclosure.hi) + 1e-12 * abs(value)


_DERIVATION: dict = {}


_LEAVES = st.sampled_from([T, T, sp.Rational(3, 7), sp.Float("0.1"), sp.pi])
_UNARY_NODES = [sp.sin, sp.cos, sp.exp, sp.atan, sp.tanh, sp.Abs, sp.sqrt, sp.log, sp.asin, expm1, log1p]


def _trees(depth: int):
    if depth == 0:
        return _LEAVES
    sub = _trees(depth - 1)
    return st.one_of(
        sub,
        st.builds(lambda f, a: f(a), st.sampled_from(_UNARY_NODES), sub),
        st.builds(lambda a, b: a + b, sub, sub),
        st.builds(lambda a, b: a * b, sub, sub),
        st.builds(lambda a, b: sp.atan2(a, b), sub, sub),
        st.builds(lambda a, n: a**n, sub, st.integers(-2, 3)),
    )


@settings(max_examples=300, deadline=None)
@given(expr=_trees(3), lo=st.floats(-3.0, 3.0), width=st.floats(0.0, 2.0), frac=st.floats(0.0, 1.0))
def test_random_expressions_enclose_their_50_digit_value(expr, lo, width, frac):
    """Random trees of the supported nodes: wherever an enclosure is returned, it holds the 50-digit value at a point of the box."""
    assume(isinstance(expr, sp.Expr) and expr.free_symbols <= {T} and expr.is_finite is not False)
    try:
        enclosure = interval_eval(expr, {T: interval(lo, lo + width)})
    except (IntervalDomainError, IntervalUnsupported):  # refusing is sound (SymPy may fold a constant subtree to a complex number)
        return
    point = lo + frac * width
    try:
        ref = _mp_value(expr, mpmath.mpf(point))
    except (ValueError, ZeroDivisionError):
        return
    assume(isinstance(ref, mpmath.mpf) and mpmath.isfinite(ref))
    assert contains(enclosure, ref), (expr, lo, width, point, enclosure, ref)


_MP = {
    sp.sin: mpmath.sin,
    sp.cos: mpmath.cos,
    sp.exp: mpmath.exp,
    sp.atan: mpmath.atan,
    sp.tanh: mpmath.tanh,
    sp.Abs: abs,
    sp.sqrt: mpmath.sqrt,
    sp.log: mpmath.log,
    sp.asin: mpmath.asin,
    expm1: mpmath.expm1,
    log1p: mpmath.log1p,
}


def _mp_value(node, t):
    """The 50-digit value of a tree at ``t``, from mpmath directly (real results only: a complex one raises ValueError)."""
    if node == T:
        return t
    if node.is_Number or node is sp.pi or node is sp.E:  # exp(1) folds to E
        return (
            mpmath.mpf(sp.Float(node, 60)) if not node.is_Float else mpmath.mpf(float(node)) if node._prec <= 53 else mpmath.mpf(str(node))
        )
    if node.is_Add:
        return mpmath.fsum(_mp_value(a, t) for a in node.args)
    if node.is_Mul:
        out = mpmath.mpf(1)
        for a in node.args:
            out *= _mp_value(a, t)
        return out
    if node.is_Pow:
        base, n = _mp_value(node.args[0], t), node.args[1]
        if n == sp.Rational(1, 2):
            if base < 0:
                raise ValueError
            return mpmath.sqrt(base)
        if n == sp.Rational(-1, 2):
            if base <= 0:
                raise ValueError
            return 1 / mpmath.sqrt(base)
        if n.is_Integer:
            return base ** int(n)
        if base <= 0:
            raise ValueError
        return mpmath.power(base, mpmath.mpf(int(n.p)) / int(n.q))
    if node.func == sp.atan2:
        return mpmath.atan2(_mp_value(node.args[0], t), _mp_value(node.args[1], t))
    value = _MP[node.func](_mp_value(node.args[0], t))
    if isinstance(value, mpmath.mpc):
        raise ValueError
    return value
