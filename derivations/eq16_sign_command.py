"""Eqs. (16)-(18): the sliding-mode course command with sign, and V2_dot <= -eta |chi_tilde|.

Substitutes (16) into (14): chi_tilde_dot = -eta sign(chi_tilde) exactly, so (18) holds with equality,
alpha cancels out of chi_dot, and the manifold is reached at t = |chi_tilde(0)|/eta. Checks the
package's ``proposed-sign`` law and its ``chi_c_sign`` term against (16).

Run ``python derivations/eq16_sign_command.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import HOLDS, PAPER_GAINS, PAPER_PATHS, Finding, alpha, chi, chi_t, e, eta, k, run, t, v_g

from acvf_design.codegen.load import load_function, load_program
from acvf_design.laws.derive import derive

chi_tilde = sp.Symbol("chi_tilde", real=True)
chi_t_dot = sp.Symbol("chi_t_dot", real=True)


def factor(e_value: sp.Expr) -> sp.Expr:
    """k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2), the factor of (13)-(16)."""
    decay = sp.exp(-k * sp.Abs(e_value))
    return k * decay / sp.sqrt(1 - (1 - decay) ** 2)


def command(switch: sp.Expr) -> sp.Expr:
    """(16)/(19) with the switching term ``switch`` (sign(chi_tilde) or sat(chi_tilde/eps))."""
    return chi + chi_t_dot / alpha + v_g / alpha * factor(e) * sp.sin(chi_t - chi) / sp.cos(chi_t) - eta / alpha * switch


def eq14(chi_c: sp.Expr) -> sp.Expr:
    """(14) for a given command."""
    return alpha * (chi_c - chi) - chi_t_dot - factor(e) * v_g * sp.sin(chi_t - chi) / sp.cos(chi_t)


def check_closed_loop_error_rate() -> Finding:
    """(16) in (14) gives chi_tilde_dot = -eta sign(chi_tilde), and V2_dot = -eta |chi_tilde| (18 with equality)."""
    rate = sp.simplify(eq14(command(sp.sign(chi_tilde))))
    assert sp.simplify(rate + eta * sp.sign(chi_tilde)) == 0, rate
    v2_dot = chi_tilde * rate
    assert sp.simplify(v2_dot + eta * sp.Abs(chi_tilde)) == 0, v2_dot
    return Finding(HOLDS, "(16) in (14) gives chi_tilde_dot = -eta sign(chi_tilde), so V2_dot = -eta|chi_tilde|: (18) holds, with equality")


def check_alpha_cancels() -> Finding:
    """chi_dot = alpha (chi_c - chi) under (16) does not depend on alpha."""
    chi_dot = sp.expand(alpha * (command(sp.sign(chi_tilde)) - chi))
    assert sp.diff(chi_dot, alpha) == 0
    return Finding(
        HOLDS, "alpha cancels: chi_dot = alpha(chi_c - chi) = chi_t_dot + (d chi_d/de) e_dot - eta sign(chi_tilde) for any alpha > 0"
    )


def check_reaching_time() -> Finding:
    """chi_tilde(t) = sign(c0)(|c0| - eta t) solves chi_tilde_dot = -eta sign(chi_tilde) and reaches 0 at t = |c0|/eta."""
    c0 = sp.Symbol("c0", positive=True)
    solution = c0 - eta * t  # the case chi_tilde(0) = c0 > 0; the negative case is its mirror image
    w = sp.Symbol("w", positive=True)
    before = c0 / eta * w / (1 + w)  # every time in [0, c0/eta) is of this form for some w > 0 (or is 0)
    residual = solution.diff(t) + eta * sp.sign(sp.simplify(solution.subs(t, before)))
    assert sp.simplify(residual) == 0, residual
    assert sp.solve(sp.Eq(solution, 0), t) == [c0 / eta]
    return Finding(
        HOLDS,
        "finite-time reaching: |chi_tilde| falls at the constant rate eta and reaches the manifold at t = |chi_tilde(0)|/eta "
        "(<= pi/eta for the wrapped error)",
    )


def check_package_sign_law() -> Finding:
    """The package's proposed-sign chi_c and the chi_c_sign term of the sat law equal (16) on the paper's paths."""
    rng = np.random.default_rng(16)
    for text in PAPER_PATHS:
        sign_program = derive(text, "proposed-sign").program
        guidance = load_program(sign_program)
        sat_derivation = derive(text, "proposed")
        sign_term = load_function({"chi_c": sat_derivation.expanded("chi_c_sign")}, sign_program.inputs, sat_derivation.program.params)
        n = 300
        xs, ys = rng.uniform(-150, 150, n), rng.uniform(-200, 200, n)
        chis, speeds = rng.uniform(-math.pi, math.pi, n), rng.uniform(5, 15, n)
        gains = {"k": PAPER_GAINS["k"], "eta": 1.3, "alpha": 0.7}
        terms = guidance(xs, ys, chis, speeds, **gains)
        slope = gains["k"] * np.sqrt(np.exp(-gains["k"] * np.abs(terms["e"])) / (2 - np.exp(-gains["k"] * np.abs(terms["e"]))))
        expected = (
            chis
            + terms["chi_t_dot"] / gains["alpha"]
            + speeds / gains["alpha"] * slope * np.sin(terms["chi_t"] - chis) / np.cos(terms["chi_t"])
            - gains["eta"] / gains["alpha"] * np.sign(terms["chi_tilde"])
        )
        assert np.allclose(terms["chi_c"], expected, rtol=1e-9, atol=1e-12), text
        from_sat_law = sign_term(xs, ys, chis, speeds, **dict(gains, eps=0.4))["chi_c"]
        assert np.allclose(from_sat_law, terms["chi_c"], rtol=1e-12, atol=1e-12), text
    return Finding(
        HOLDS,
        "acvf_design's proposed-sign chi_c, and the chi_c_sign term of the sat law, equal (16) at 300 random states per paper path",
    )


CHECKS = (check_closed_loop_error_rate, check_alpha_cancels, check_reaching_time, check_package_sign_law)


def main() -> int:
    """Print the findings on eqs. (16)-(18); non-zero if any check fails."""
    return run("Eqs. (16)-(18): sliding-mode command with sign", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
