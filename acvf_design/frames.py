"""The toolkit's x/y frame and north-east-down (NED): the one map between them.

The toolkit's frame is flat, x/y in metres, with the course χ and the wind direction measured from +x
counter-clockwise. NED (flight stacks, JSBSim) measures headings and courses clockwise from north. The
toolkit's **+x is east and +y is north** (the same physical plane), so

- a position or a vector ``(x, y)`` is ``(east, north)``: ``north = y``, ``east = x``;
- an angle χ (counter-clockwise from +x) is the NED angle ``π/2 − χ`` (clockwise from north), and back
  the same way (the map is its own inverse);
- a turn that is positive in the toolkit (counter-clockwise, to the left) is negative in NED.

Every function works on floats, NumPy arrays and SymPy expressions alike (pass ``pi=sympy.pi`` to
:func:`ned_angle` for an exact symbolic angle); wrapping an angle to a range is left to the caller.

Examples
--------
>>> xy_to_ne(3.0, 4.0)
(4.0, 3.0)
>>> ne_to_xy(*xy_to_ne(3.0, 4.0))
(3.0, 4.0)
>>> round(ned_angle(0.0), 6)  # +x (east) is 90 degrees clockwise from north
1.570796
"""

from __future__ import annotations

import math
from typing import TypeVar

T = TypeVar("T")


def xy_to_ne(x: T, y: T) -> tuple[T, T]:
    """Toolkit ``(x, y)`` to ``(north, east)``; vectors (velocities, wind) convert the same way.

    Parameters
    ----------
    x, y
        Position or vector components in the toolkit frame (+x east, +y north).

    Returns
    -------
    tuple
        ``(north, east)``.

    Examples
    --------
    >>> xy_to_ne(1.0, 2.0)
    (2.0, 1.0)
    """
    return y, x


def ne_to_xy(north: T, east: T) -> tuple[T, T]:
    """``(north, east)`` to the toolkit's ``(x, y)``; the inverse of :func:`xy_to_ne`.

    Parameters
    ----------
    north, east
        Position or vector components in NED.

    Returns
    -------
    tuple
        ``(x, y)``.

    Examples
    --------
    >>> ne_to_xy(2.0, 1.0)
    (1.0, 2.0)
    """
    return east, north


def ned_angle(angle: T, pi: float | object = math.pi) -> T:
    """A toolkit angle (counter-clockwise from +x) as an NED angle (clockwise from north), or back: ``π/2 − angle``.

    Parameters
    ----------
    angle
        The angle in one frame (rad): a float, an array or a SymPy expression.
    pi
        The value of π to use: ``math.pi`` (default) or ``sympy.pi`` for an exact symbolic angle.

    Returns
    -------
    same type as ``angle``
        The angle in the other frame, not wrapped.

    Examples
    --------
    >>> import math
    >>> ned_angle(math.pi / 2)  # north is 0 in NED
    0.0
    >>> import sympy as sp
    >>> ned_angle(sp.Symbol("course"), sp.pi)
    -course + pi/2
    """
    return pi / 2 - angle  # type: ignore[operator, return-value]


def ned_turn(value: T) -> T:
    """A signed turn (course rate, course error, bank) in the toolkit's sense as one in NED's sense, or back.

    Parameters
    ----------
    value
        Positive counter-clockwise (left) in the toolkit, or positive clockwise (right) in NED.

    Returns
    -------
    same type as ``value``
        ``-value``.

    Examples
    --------
    >>> ned_turn(0.2)
    -0.2
    """
    return -value  # type: ignore[operator, return-value]


__all__ = ["ne_to_xy", "ned_angle", "ned_turn", "xy_to_ne"]
