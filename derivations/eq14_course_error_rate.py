"""Eqs. (12), (14), (15): the course-error rate and V2_dot.

chi_tilde = chi - chi_d with chi_dot = alpha (chi_c - chi) (3) gives (12); substituting (13) gives (14);
V2 = chi_tilde^2/2 gives (15). Also checks that the package's wrapped chi_tilde = atan2(sin, cos) has
the same rate, and the package's analysis program against (14).

Run ``python derivations/eq14_course_error_rate.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import HOLDS, PAPER_GAINS, PAPER_PATHS, Finding, alpha, chi, chi_t, e, is_zero, k, run, t, v_g

from acvf_design.codegen.load import load_program
from acvf_design.laws.derive import derive

chi_c = sp.Symbol("chi_c", real=True)
chi_t_dot = sp.Symbol("chi_t_dot", real=True)


def factor(e_value: sp.Expr) -> sp.Expr:
    """The factor k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2) of (13)-(16)."""
    decay = sp.exp(-k * sp.Abs(e_value))
    return k * decay / sp.sqrt(1 - (1 - decay) ** 2)


def paper_eq14() -> sp.Expr:
    """(14) as printed."""
    return alpha * (chi_c - chi) - chi_t_dot - factor(e) * v_g * sp.sin(chi_t - chi) / sp.cos(chi_t)


def check_eq12_and_eq14() -> Finding:
    """d/dt (chi - chi_d) with (3) is (12); with (13) substituted it is (14)."""
    big_chi, big_chi_d = sp.Function("CHI")(t), sp.Function("CHI_D")(t)
    rate = (big_chi - big_chi_d).diff(t)
    chi_d_dot = chi_t_dot + factor(e) * v_g * sp.sin(chi_t - chi) / sp.cos(chi_t)  # (13)
    eq12 = rate.subs(big_chi.diff(t), alpha * (chi_c - chi))
    assert is_zero(eq12.subs(big_chi_d.diff(t), sp.Symbol("chi_d_dot")) - (alpha * (chi_c - chi) - sp.Symbol("chi_d_dot")))
    assert is_zero(eq12.subs(big_chi_d.diff(t), chi_d_dot) - paper_eq14())
    return Finding(HOLDS, "chi_tilde_dot = alpha(chi_c - chi) - chi_d_dot (12), and with (13) it is (14) as printed")


def check_eq15() -> Finding:
    """V2 = chi_tilde^2/2 gives V2_dot = chi_tilde * (14), which is (15)."""
    big_tilde = sp.Function("TILDE")(t)
    v2_dot = (big_tilde**2 / 2).diff(t)
    chi_tilde = sp.Symbol("chi_tilde", real=True)
    assert is_zero(v2_dot.subs(big_tilde.diff(t), paper_eq14()).subs(big_tilde, chi_tilde) - chi_tilde * paper_eq14())
    return Finding(HOLDS, "V2_dot = chi_tilde * chi_tilde_dot, which with (14) is (15) as printed")


def check_wrapped_error_rate() -> Finding:
    """The package wraps chi_tilde to (-pi, pi] as atan2(sin d, cos d); its derivative in d is 1, so (12) is unchanged."""
    d = sp.Symbol("d", real=True)
    assert sp.simplify(sp.atan2(sp.sin(d), sp.cos(d)).diff(d)) == 1
    return Finding(HOLDS, "wrapping chi_tilde as atan2(sin, cos) leaves its rate unchanged (derivative 1 away from the cut at +-pi)")


def check_package_analysis() -> Finding:
    """The package's chi_tilde_dot equals (14) with its own chi_c and chi_t_dot, on the paper's paths."""
    rng = np.random.default_rng(14)
    for text in PAPER_PATHS:
        derivation = derive(text)
        guidance, analysis = load_program(derivation.program), load_program(derivation.analysis)
        n = 300
        xs, ys = rng.uniform(-150, 150, n), rng.uniform(-200, 200, n)
        chis, speeds = rng.uniform(-math.pi, math.pi, n), rng.uniform(5, 15, n)
        gains = dict(PAPER_GAINS, alpha=2.5)
        terms = guidance(xs, ys, chis, speeds, **gains)
        out = analysis(xs, ys, chis, speeds, **gains, mu=1.0)
        decay = np.exp(-gains["k"] * np.abs(terms["e"]))
        slope = gains["k"] * np.sqrt(decay / (2 - decay))
        expected = (
            gains["alpha"] * (terms["chi_c"] - chis)
            - terms["chi_t_dot"]
            - slope * speeds * np.sin(terms["chi_t"] - chis) / np.cos(terms["chi_t"])
        )
        assert np.allclose(out["chi_tilde_dot"], expected, rtol=1e-9, atol=1e-12), text
    return Finding(HOLDS, "acvf_design's chi_tilde_dot equals (14) at 300 random states per paper path (alpha = 2.5)")


CHECKS = (check_eq12_and_eq14, check_eq15, check_wrapped_error_rate, check_package_analysis)


def main() -> int:
    """Print the findings on eqs. (12), (14), (15); non-zero if any check fails."""
    return run("Eqs. (12), (14), (15): course-error rate", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
