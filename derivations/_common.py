"""What every derivation script shares: the symbols of the paper, a finding, and a ``run`` for ``main()``.

A derivation script is a tuple ``CHECKS`` of functions. Each re-derives one statement of the paper
with SymPy, asserts what is true (the paper's printed result where it holds, the corrected result
where it does not) and returns a :class:`Finding` saying which. ``run`` prints the findings and
returns the exit status, so ``python derivations/eqNN_*.py`` fails loudly and pytest can call the
checks one by one.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sp

#: The paper's printed result holds.
HOLDS = "holds"
#: The paper's printed result is wrong; the finding states and asserts the true one.
WRONG = "paper is wrong"
#: The result holds only under an assumption the paper does not state, or the argument has a gap.
LOOSE = "paper is loose"
#: A fact about the equation that the paper does not discuss (numerics, regularity).
NOTE = "note"

# Symbols of the paper (the same names and assumptions as acvf_design.symbols, so they compare equal).
x, y = sp.symbols("x y", real=True)
chi = sp.Symbol("chi", real=True)
v_g = sp.Symbol("v_g", positive=True)
t = sp.Symbol("t", real=True)
k, eta, eps, alpha, mu = (sp.Symbol(name, positive=True) for name in ("k", "eta", "eps", "alpha", "mu"))
#: Tangent course chi_t in (-pi/2, pi/2) and the tracking error e, as free symbols.
chi_t = sp.Symbol("chi_t", real=True)
e = sp.Symbol("e", real=True)
#: A generic path y = f(x).
f = sp.Function("f")

#: The paper's numerical set-up (Section IV): gains and the wind.
PAPER_GAINS = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0}
PAPER_AIRSPEED = 10.0
PAPER_WIND = (5.0, 30.0)  # m/s, degrees (the direction the air moves toward)
PAPER_PATHS = ("0.008*x**2", "0.0005*x**3 - 0.05*x**2 + 0.5*x", "10*sin(0.05*x)")


@dataclass(frozen=True)
class Finding:
    """What one check established: its status (:data:`HOLDS`, :data:`WRONG`, ...) and a sentence."""

    status: str
    text: str


Check = Callable[[], Finding]


def is_zero(expr: sp.Expr) -> bool:
    """True where SymPy proves ``expr`` identically zero (trigonometric identities expanded first)."""
    return sp.simplify(sp.expand_trig(sp.simplify(expr))) == 0


def paper_chi_d(e_value: sp.Expr, chi_t_value: sp.Expr, k_value: sp.Expr) -> sp.Expr:
    """The desired course (7) exactly as printed, as a SymPy Piecewise."""
    return sp.Piecewise(
        (chi_t_value - sp.pi / 2 + sp.acos(1 - sp.exp(k_value * e_value)), e_value <= 0),
        (chi_t_value + sp.pi / 2 - sp.acos(1 - sp.exp(-k_value * e_value)), True),
    )


def run(title: str, checks: Sequence[Check]) -> int:
    """Run ``checks``, print one line per finding (and the error of any that fails); 0 if all pass."""
    print(title)
    failed = 0
    for check in checks:
        try:
            finding = check()
        except Exception as exc:  # a failed assertion or a broken derivation: report it and go on
            failed += 1
            print(f"  FAILED  {check.__name__}: {type(exc).__name__}: {exc}")
            traceback.print_exc()
        else:
            print(f"  [{finding.status}] {check.__name__}: {finding.text}")
    print(f"{len(checks) - failed} of {len(checks)} checks passed")
    return 1 if failed else 0
