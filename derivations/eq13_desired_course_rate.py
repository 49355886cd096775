"""Eq. (13): chi_d_dot = chi_t_dot + k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2) * v_g sin(chi_t - chi)/cos chi_t.

Re-derives d chi_d/de from (7) on each branch and chi_t_dot for a generic f; checks the stable form
k sqrt(E/(2 - E)), E = exp(-k|e|), against the paper's factor symbolically and in float64; and
checks the package's chi_d_dot against the chain rule of its own chi_d along the motion.

Run ``python derivations/eq13_desired_course_rate.py``.
"""

from __future__ import annotations

import math
import sys

import mpmath
import numpy as np
import sympy as sp
from _common import HOLDS, NOTE, PAPER_GAINS, PAPER_PATHS, Finding, chi, f, is_zero, k, run, t, v_g, x, y

from acvf_design.codegen.load import load_function, load_program
from acvf_design.laws.derive import derive
from acvf_design.laws.sliding_mode import arccosine_profile
from acvf_design.paths.language import real_derivative

e_pos = sp.Symbol("e", positive=True)
big_e = sp.Symbol("E", positive=True)


def paper_factor(e_value: sp.Expr) -> sp.Expr:
    """The factor of (13) as printed: k exp(-k|e|) / sqrt(1 - (1 - exp(-k|e|))^2)."""
    decay = sp.exp(-k * sp.Abs(e_value))
    return k * decay / sp.sqrt(1 - (1 - decay) ** 2)


def exact_slope(gain: float, e_value: float) -> float:
    """k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2) in 40-digit arithmetic."""
    with mpmath.workdps(40):
        decay = mpmath.exp(-mpmath.mpf(gain) * abs(mpmath.mpf(e_value)))
        return float(mpmath.mpf(gain) * decay / mpmath.sqrt(1 - (1 - decay) ** 2))


def check_slope_both_branches() -> Finding:
    """d chi_d/de from each branch of (7) is the factor printed in (13)."""
    e = sp.Symbol("e", real=True)
    above = sp.pi / 2 - sp.acos(1 - sp.exp(-k * e))
    below = -sp.pi / 2 + sp.acos(1 - sp.exp(k * e))
    assert is_zero(above.diff(e).subs(e, e_pos) - paper_factor(e_pos))
    assert is_zero(below.diff(e).subs(e, -e_pos) - paper_factor(-e_pos))
    return Finding(HOLDS, "d chi_d/de = k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2) on both branches of (7), as printed in (13)")


def check_chain_rule() -> Finding:
    """chi_d(t) = chi_t(x(t)) + delta(e(t)) gives chi_t_dot + delta'(e) e_dot with e_dot from (6) at the actual chi."""
    big_x, big_y, big_chi = (sp.Function(name)(t) for name in ("X", "Y", "CHI"))
    delta = sp.Function("delta")
    chi_d = sp.atan(f(big_x).diff(big_x)) + delta(f(big_x) - big_y)
    kinematics = {big_x.diff(t): v_g * sp.cos(big_chi), big_y.diff(t): v_g * sp.sin(big_chi)}
    rate = chi_d.diff(t).subs(kinematics).subs(big_chi, chi).subs({big_x: x, big_y: y}).doit()
    slope, curvature = f(x).diff(x), f(x).diff(x, 2)
    chi_t_dot = curvature * v_g * sp.cos(chi) / (1 + slope**2)
    e_dot = v_g * sp.sin(sp.atan(slope) - chi) / sp.cos(sp.atan(slope))
    delta_prime = sp.Subs(sp.Derivative(delta(sp.Symbol("u")), sp.Symbol("u")), sp.Symbol("u"), f(x) - y).doit()
    assert is_zero(rate - (chi_t_dot + delta_prime * e_dot)), rate
    return Finding(
        HOLDS,
        "chi_d_dot = chi_t_dot + (d chi_d/de) e_dot with e_dot = v_g sin(chi_t - chi)/cos(chi_t) at the actual course chi "
        "(not chi_d) and chi_t_dot = f'' v_g cos(chi)/(1 + f'^2), which the paper uses but does not write out",
    )


def check_stable_form() -> Finding:
    """k E/sqrt(1 - (1 - E)^2) = k sqrt(E/(2 - E)) for E in (0, 1], and the package uses the latter."""
    paper = k * big_e / sp.sqrt(1 - (1 - big_e) ** 2)
    stable = k * sp.sqrt(big_e / (2 - big_e))
    # 1 - (1 - E)^2 = E (2 - E); both sides are positive for 0 < E <= 1, so equal squares mean equal values.
    assert sp.expand(1 - (1 - big_e) ** 2 - big_e * (2 - big_e)) == 0
    assert sp.simplify(paper**2 - stable**2) == 0
    e = sp.Symbol("e", real=True)
    _, slope = arccosine_profile(e, k)
    assert is_zero(slope.subs(e, e_pos) - stable.subs(big_e, sp.exp(-k * e_pos)))
    assert is_zero(slope.subs(e, -e_pos) - stable.subs(big_e, sp.exp(-k * e_pos)))
    assert sp.simplify(slope.subs(e, 0) - k) == 0
    return Finding(HOLDS, "1 - (1 - E)^2 = E(2 - E), so the paper's factor equals k sqrt(E/(2 - E)); at e = 0 both are k")


def check_float64_behaviour() -> Finding:
    """In float64 the paper's factor is 0/0-prone: inf once 1 - E rounds to 1, NaN once E underflows; the stable form is not."""
    gain = PAPER_GAINS["k"]
    e_grid = np.concatenate([np.linspace(0.0, 400.0, 40001), [1e3, 1e4]])
    decay = np.exp(-gain * e_grid)
    with np.errstate(all="ignore"):
        paper = gain * decay / np.sqrt(1 - (1 - decay) ** 2)
    stable = gain * np.sqrt(decay / (2 - decay))
    assert np.all(np.isfinite(stable))
    first_bad = float(e_grid[np.argmax(~np.isfinite(paper))])
    assert not np.all(np.isfinite(paper)) and np.isnan(paper[-1])
    # Where both are finite, the paper's form already loses digits to cancellation in 1 - (1 - E)^2.
    finite = np.isfinite(paper) & (e_grid > 0)
    exact = np.array([exact_slope(gain, v) for v in e_grid[finite][::500]])
    rel_paper = np.max(np.abs(paper[finite][::500] - exact) / exact)
    rel_stable = np.max(np.abs(stable[finite][::500] - exact) / exact)
    assert rel_stable < 1e-14 and rel_paper > 1e3 * rel_stable
    assert math.isclose(first_bad, -math.log(2.0**-54) / gain, rel_tol=0.05)
    return Finding(
        NOTE,
        f"with k = {gain}: the paper's factor is inf from |e| = {first_bad:.1f} m (1 - E rounds to 1) and NaN at |e| = 1e4 "
        f"(E underflows), and before that loses digits (worst relative error {rel_paper:.1e}); k sqrt(E/(2 - E)) stays "
        f"finite with relative error {rel_stable:.1e}",
    )


def check_package_rate_is_chain_rule() -> Finding:
    """The package's chi_d_dot equals d/dt of its own chi_d(x, y) along x_dot = v_g cos chi, y_dot = v_g sin chi."""
    rng = np.random.default_rng(13)
    for text in PAPER_PATHS:
        derivation = derive(text)
        program = derivation.program
        chi_d = program.expression("chi_d")
        along = real_derivative(chi_d, x) * v_g * sp.cos(chi) + real_derivative(chi_d, y) * v_g * sp.sin(chi)
        params = [p for p in program.params if p.name in {"k"}]
        chain = load_function({"rate": along}, program.inputs, params)
        guidance = load_program(program)
        xs = rng.uniform(-150, 150, 300)
        f_x = guidance(xs, 0.0, 0.0, 1.0, **PAPER_GAINS)["e"]
        ys = f_x - rng.normal(0, 40, 300)
        chis = rng.uniform(-math.pi, math.pi, 300)
        speeds = rng.uniform(5, 15, 300)
        want = chain(xs, ys, chis, speeds, k=PAPER_GAINS["k"])["rate"]
        got = guidance(xs, ys, chis, speeds, **PAPER_GAINS)["chi_d_dot"]
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12), text
    return Finding(HOLDS, "acvf_design's chi_d_dot equals the chain rule of its chi_d(x, y) at 300 random states per paper path")


CHECKS = (check_slope_both_branches, check_chain_rule, check_stable_form, check_float64_behaviour, check_package_rate_is_chain_rule)


def main() -> int:
    """Print the findings on eq. (13); non-zero if any check fails."""
    return run("Eq. (13): desired-course rate", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
