"""Eqs. (19)-(20): the sliding-mode course command with the saturation sat(chi_tilde/eps).

Substitutes (19) into (14): chi_tilde_dot = -eta sat(chi_tilde/eps). Outside the boundary layer
|chi_tilde| > eps this is the sign law (finite-time reaching of the layer); inside it is linear,
chi_tilde_dot = -(eta/eps) chi_tilde, so the manifold itself is reached only asymptotically. Checks the
package's sat (Min/Max) against (20) and its chi_c against (19).

Run ``python derivations/eq19_sat_command.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import (
    HOLDS,
    NOTE,
    PAPER_AIRSPEED,
    PAPER_GAINS,
    PAPER_PATHS,
    PAPER_WIND,
    Finding,
    alpha,
    chi,
    chi_t,
    e,
    eps,
    eta,
    k,
    run,
    t,
    v_g,
)

from acvf_design.codegen.load import load_function, load_program
from acvf_design.laws.base import sat
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model, ground_speed

chi_tilde = sp.Symbol("chi_tilde", real=True)
chi_t_dot = sp.Symbol("chi_t_dot", real=True)


def factor(e_value: sp.Expr) -> sp.Expr:
    """k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2), the factor of (13)-(19)."""
    decay = sp.exp(-k * sp.Abs(e_value))
    return k * decay / sp.sqrt(1 - (1 - decay) ** 2)


def paper_sat(z: sp.Expr) -> sp.Expr:
    """(20) as printed."""
    return sp.Piecewise((z, sp.Abs(z) <= 1), (sp.sign(z), True))


def command(switch: sp.Expr) -> sp.Expr:
    """(19) with the switching term ``switch``."""
    return chi + chi_t_dot / alpha + v_g / alpha * factor(e) * sp.sin(chi_t - chi) / sp.cos(chi_t) - eta / alpha * switch


def eq14(chi_c: sp.Expr) -> sp.Expr:
    """(14) for a given command."""
    return alpha * (chi_c - chi) - chi_t_dot - factor(e) * v_g * sp.sin(chi_t - chi) / sp.cos(chi_t)


def check_sat_is_eq20() -> Finding:
    """The package's sat(z) = Min(1, Max(-1, z)) is (20): z inside [-1, 1], sign(z) outside."""
    z = sp.Symbol("z", real=True)
    grid = np.concatenate([np.linspace(-3, 3, 601), [-1.0, 1.0, 0.0, -1e300, 1e300, 1 - 2**-52, -1 - 2**-52]])
    ours = load_function({"s": sat(z)}, (z,))(grid)["s"]
    for value, got in zip(grid, np.broadcast_to(ours, grid.shape), strict=True):
        assert got == float(paper_sat(sp.Float(value))), value
    d = sp.Symbol("d", nonnegative=True)
    assert sat(1 + d) == 1 and sat(-1 - d) == -1  # SymPy proves the outside branches symbolically
    return Finding(HOLDS, "Min(1, Max(-1, z)) equals (20) exactly (608 points, and symbolically outside [-1, 1])")


def check_closed_loop_error_rate() -> Finding:
    """(19) in (14) gives chi_tilde_dot = -eta sat(chi_tilde/eps); alpha cancels out of chi_dot."""
    rate = sp.simplify(eq14(command(sat(chi_tilde / eps))))
    assert sp.simplify(rate + eta * sat(chi_tilde / eps)) == 0, rate
    assert sp.diff(sp.expand(alpha * (command(sat(chi_tilde / eps)) - chi)), alpha) == 0
    return Finding(HOLDS, "(19) in (14) gives chi_tilde_dot = -eta sat(chi_tilde/eps) for any alpha (alpha cancels out of chi_dot)")


def check_boundary_layer_dynamics() -> Finding:
    """Outside the layer |chi_tilde| falls at rate eta; inside it decays as exp(-eta t/eps) and never reaches 0."""
    c0 = sp.Symbol("c0", positive=True)
    inside = sp.Function("c")
    solution = sp.dsolve(sp.Eq(inside(t).diff(t), -eta / eps * inside(t)), inside(t), ics={inside(0): c0 * eps})
    assert sp.simplify(solution.rhs - c0 * eps * sp.exp(-eta * t / eps)) == 0
    assert solution.rhs.subs(t, sp.Symbol("T", positive=True)).is_positive  # never 0 in finite time
    # From chi_tilde(0) > eps the layer is reached at t_b = (chi_tilde(0) - eps)/eta (the sign law there).
    start = sp.Symbol("chi0", positive=True)
    t_b = sp.solve(sp.Eq(start + eps - eta * t, eps), t)[0]
    assert sp.simplify(t_b - start / eta) == 0
    return Finding(
        NOTE,
        "with sat the manifold S is reached only asymptotically: the layer |chi_tilde| <= eps is reached in finite time "
        "((|chi_tilde(0)| - eps)/eta), inside it chi_tilde = chi_tilde_b exp(-eta t/eps); the finite-time reachability stated "
        "after (18) belongs to the sign law (16) only (the paper does not claim it for (19), but Fig. 3-5 runs use (19))",
    )


def check_paper_case_in_layer() -> Finding:
    """The paper's comparison start (-100, -20, 90 deg) on 10 sin(0.05 x) begins inside the layer eps = 1 rad."""
    derivation = derive(PAPER_PATHS[2])
    guidance = load_program(derivation.program, backend="math")
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    chi0 = math.radians(90.0)
    speed = ground_speed(chi0, model.airspeed, *model.wind, xp=math)
    terms = guidance(-100.0, -20.0, chi0, speed, **PAPER_GAINS)
    assert abs(terms["chi_tilde"]) < PAPER_GAINS["eps"]
    return Finding(
        NOTE,
        f"at the Table I start chi_tilde = {terms['chi_tilde']:.4f} rad is inside the layer eps = 1 rad (57 deg): the course "
        "error decays exponentially from t = 0 and the run never slides on S in finite time",
    )


def check_package_sat_law() -> Finding:
    """The package's chi_c equals (19) on the paper's paths, with gains other than the defaults."""
    rng = np.random.default_rng(19)
    for text in PAPER_PATHS:
        guidance = load_program(derive(text).program)
        n = 300
        xs, ys = rng.uniform(-150, 150, n), rng.uniform(-200, 200, n)
        chis, speeds = rng.uniform(-math.pi, math.pi, n), rng.uniform(5, 15, n)
        gains = {"k": 0.3, "eta": 0.8, "eps": 0.35, "alpha": 1.7}
        terms = guidance(xs, ys, chis, speeds, **gains)
        decay = np.exp(-gains["k"] * np.abs(terms["e"]))
        slope = gains["k"] * np.sqrt(decay / (2 - decay))
        expected = (
            chis
            + terms["chi_t_dot"] / gains["alpha"]
            + speeds / gains["alpha"] * slope * np.sin(terms["chi_t"] - chis) / np.cos(terms["chi_t"])
            - gains["eta"] / gains["alpha"] * np.clip(terms["chi_tilde"] / gains["eps"], -1, 1)
        )
        assert np.allclose(terms["chi_c"], expected, rtol=1e-9, atol=1e-12), text
    return Finding(
        HOLDS, "acvf_design's chi_c equals (19) at 300 random states per paper path (k = 0.3, eta = 0.8, eps = 0.35, alpha = 1.7)"
    )


CHECKS = (check_sat_is_eq20, check_closed_loop_error_rate, check_boundary_layer_dynamics, check_paper_case_in_layer, check_package_sat_law)


def main() -> int:
    """Print the findings on eqs. (19)-(20); non-zero if any check fails."""
    return run("Eqs. (19)-(20): sliding-mode command with sat", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
