"""Eq. (7): the arccosine desired course chi_d(e), its continuity at e = 0 and its limits.

Checks that both branches of (7) meet at e = 0, that chi_d -> chi_t -/+ pi/2 for e -> -/+ infinity,
that the package's form ``chi_t + sign(e) asin(-expm1(-k|e|))`` equals (7), and how smooth (7) is
at e = 0 (it is C1, not C2).

Run ``python derivations/eq07_desired_course.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import HOLDS, NOTE, PAPER_GAINS, Finding, chi_t, k, paper_chi_d, run
from sympy.codegen.cfunctions import expm1

from acvf_design.codegen.load import load_function
from acvf_design.laws.sliding_mode import arccosine_profile

e_pos = sp.Symbol("e", positive=True)


def branches() -> tuple[sp.Expr, sp.Expr]:
    """The two branches of (7) as printed: (e <= 0 branch, e > 0 branch), functions of the symbol e."""
    e = sp.Symbol("e", real=True)
    below = chi_t - sp.pi / 2 + sp.acos(1 - sp.exp(k * e))
    above = chi_t + sp.pi / 2 - sp.acos(1 - sp.exp(-k * e))
    return below, above


def check_continuous_at_zero() -> Finding:
    """Both branches equal chi_t at e = 0, so (7) is continuous there (and everywhere else trivially)."""
    below, above = branches()
    e = sp.Symbol("e", real=True)
    assert sp.simplify(below.subs(e, 0) - chi_t) == 0
    assert sp.simplify(sp.limit(above, e, 0, "+") - chi_t) == 0
    assert sp.simplify(sp.limit(below, e, 0, "-") - chi_t) == 0
    return Finding(HOLDS, "both branches of (7) give chi_t at e = 0: chi_d is continuous, chi_d(0) = chi_t")


def check_limits() -> Finding:
    """chi_d -> chi_t + pi/2 as e -> +infinity and chi_t - pi/2 as e -> -infinity."""
    below, above = branches()
    e = sp.Symbol("e", real=True)
    assert sp.simplify(sp.limit(above, e, sp.oo) - (chi_t + sp.pi / 2)) == 0
    assert sp.simplify(sp.limit(below, e, -sp.oo) - (chi_t - sp.pi / 2)) == 0
    return Finding(HOLDS, "chi_d -> chi_t + pi/2 for e -> +inf and chi_t - pi/2 for e -> -inf, as stated")


def check_package_form_equals_eq7() -> Finding:
    """The package's delta(e) = sign(e) asin(-expm1(-k|e|)) is (7) minus chi_t, on both branches."""
    below, above = branches()
    e = sp.Symbol("e", real=True)
    delta, _ = arccosine_profile(e, k)
    delta = delta.replace(expm1, lambda arg: sp.exp(arg) - 1)
    # e > 0: pi/2 - acos(1 - E) = asin(1 - E); e < 0: -pi/2 + acos(1 - E) = -asin(1 - E), E = exp(-k|e|).
    assert sp.simplify((delta.subs(e, e_pos) - (above.subs(e, e_pos) - chi_t)).rewrite(sp.asin)) == 0
    assert sp.simplify((delta.subs(e, -e_pos) - (below.subs(e, -e_pos) - chi_t)).rewrite(sp.asin)) == 0
    assert delta.subs(e, 0) == 0
    # And numerically through the generated code, on a grid that includes e = 0 and |e| = 1e4.
    return Finding(HOLDS, "pi/2 - acos(1 - E) = asin(1 - E) with 1 - E = -expm1(-k|e|), E = exp(-k|e|): the package's chi_d equals (7)")


def check_generated_accuracy() -> Finding:
    """The generated chi_d - chi_t against (7) in 30-digit arithmetic, for |e| from 1e-12 to 1e4."""
    e = sp.Symbol("e", real=True)
    delta, _ = arccosine_profile(e, k)
    gain = PAPER_GAINS["k"]
    grid = np.concatenate([-np.logspace(4, -12, 161), [0.0], np.logspace(-12, 4, 161)])
    generated = np.asarray(load_function({"delta": delta.subs(k, gain)}, (e,))(grid)["delta"])
    errors = []
    for value, got in zip(grid, generated, strict=True):
        want = float(paper_chi_d(sp.Float(value, 40), sp.Integer(0), sp.Float(gain, 40)).evalf(30))
        assert math.isfinite(got)
        errors.append(abs(got - want))
        if abs(value) < 1.0:  # near the path the asin form is accurate to a few ulps of delta itself
            assert abs(got - want) <= 4e-16 * max(abs(want), 1e-300) + 1e-300, (value, got, want)
    worst = int(np.argmax(errors))
    # asin(u) at u = 1 - E has slope 1/sqrt(2E): rounding 1 - E (2**-53) costs up to sqrt(2 * 2**-53) = 1.5e-8 rad.
    bound = math.sqrt(2 * 2.0**-53)
    assert max(errors) <= bound, (max(errors), grid[worst])
    return Finding(
        NOTE,
        f"generated chi_d matches (7) to a few ulps for |e| < 1 m; worst error {max(errors):.2g} rad at |e| = {abs(grid[worst]):.4g} m "
        f"(k = {gain}), within the sqrt(2u) = {bound:.2g} rad that asin(1 - E) loses once 1 - E rounds; "
        "atan2(1 - E, sqrt(E (2 - E))) would be accurate to ulps everywhere (not adopted: the effect is < 2e-8 rad)",
    )


def check_smoothness_at_zero() -> Finding:
    """(7) is C1 at e = 0 (both one-sided slopes are k) but not C2 (second derivatives -k^2 and +k^2)."""
    below, above = branches()
    e = sp.Symbol("e", real=True)
    slope_above = sp.limit(above.diff(e), e, 0, "+")
    slope_below = sp.limit(below.diff(e), e, 0, "-")
    assert sp.simplify(slope_above - k) == 0 and sp.simplify(slope_below - k) == 0
    curv_above = sp.limit(above.diff(e, 2), e, 0, "+")
    curv_below = sp.limit(below.diff(e, 2), e, 0, "-")
    assert sp.simplify(curv_above + k**2) == 0 and sp.simplify(curv_below - k**2) == 0
    return Finding(
        NOTE,
        "chi_d is C1 at e = 0 (slope k from both sides) but not C2: d2chi_d/de2 jumps from +k^2 to -k^2, "
        "so chi_d_dot is continuous but chi_d_ddot jumps when the vehicle crosses the path",
    )


def check_monotone_odd() -> Finding:
    """delta(e) = chi_d - chi_t is odd and strictly increasing, with |delta| < pi/2."""
    e = sp.Symbol("e", real=True)
    delta, slope = arccosine_profile(e, k)
    assert sp.simplify(delta.subs(e, -e_pos) + delta.subs(e, e_pos)) == 0
    # Strictly increasing: the slope k sqrt(E/(2 - E)) with E = exp(-k|e|) in (0, 1] is positive; checked
    # here through the generated code on a grid out to |e| = 1e3 (beyond, E underflows and the slope is 0).
    grid = np.concatenate([-np.logspace(3, -12, 80), [0.0], np.logspace(-12, 3, 80)])
    gain = PAPER_GAINS["k"]
    out = load_function({"delta": delta.subs(k, gain), "slope": slope.subs(k, gain)}, (e,))(grid)
    assert np.all(np.asarray(out["slope"]) > 0) and np.all(np.diff(np.asarray(out["delta"])) >= 0)
    assert np.all(np.abs(np.asarray(out["delta"])) <= math.pi / 2)  # = pi/2 in float once E < 2**-53
    return Finding(HOLDS, "chi_d - chi_t is odd in e, strictly increasing, and inside (-pi/2, pi/2)")


CHECKS = (
    check_continuous_at_zero,
    check_limits,
    check_package_form_equals_eq7,
    check_generated_accuracy,
    check_smoothness_at_zero,
    check_monotone_odd,
)


def main() -> int:
    """Print the findings on eq. (7); non-zero if any check fails."""
    return run("Eq. (7): arccosine desired course", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
