"""The SymPy symbols shared by paths, laws, code generation and verification.

State and inputs are real; gains are positive so that SymPy may simplify with them.
"""

from __future__ import annotations

import sympy as sp

# Position in the inertial frame (m), course angle from +x counter-clockwise (rad), ground speed (m/s).
x, y = sp.symbols("x y", real=True)
chi = sp.Symbol("chi", real=True)
v_g = sp.Symbol("v_g", positive=True)

# Curve parameter of parametric paths.
t = sp.Symbol("t", real=True)

#: Inputs of every generated guidance function, in call order.
STATE_INPUTS: tuple[sp.Symbol, ...] = (x, y, chi, v_g)


def param(name: str) -> sp.Symbol:
    """The positive SymPy symbol for the gain or constant called ``name``.

    Parameters
    ----------
    name
        The symbol's name.

    Returns
    -------
    sympy.Symbol
        A positive symbol.

    Examples
    --------
    >>> param("k").is_positive
    True
    """
    return sp.Symbol(name, positive=True)


def real(name: str) -> sp.Symbol:
    """A real SymPy symbol for an intermediate quantity called ``name``.

    Parameters
    ----------
    name
        The symbol's name.

    Returns
    -------
    sympy.Symbol
        A real symbol.

    Examples
    --------
    >>> real("e").is_real, real("e").is_positive
    (True, None)
    """
    return sp.Symbol(name, real=True)


__all__ = ["STATE_INPUTS", "chi", "param", "real", "t", "v_g", "x", "y"]
