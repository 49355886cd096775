"""Checks and parsing shared by the sampling boxes of :mod:`acvf_design.analysis.verify` and :mod:`acvf_design.analysis.verify_curves`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from acvf_design.errors import ParameterError


def check_sides(box: Any, names: Sequence[str]) -> None:
    """Check each side of a frozen box dataclass (two finite numbers, positive width) and store it as floats.

    The course side ``chi`` may span at most one turn.

    Raises
    ------
    ParameterError
        Naming the side that is malformed, of zero width or reversed.
    """
    for name in names:
        side = getattr(box, name)
        if len(side) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in side):
            raise ParameterError(f"box side {name} needs two finite numbers, got {side!r}")
        lo, hi = float(side[0]), float(side[1])
        if hi <= lo:
            what = "zero width" if hi == lo else "its upper end below its lower end"
            raise ParameterError(f"box side {name} = [{lo:g}, {hi:g}] has {what}")
        object.__setattr__(box, name, (lo, hi))
    if box.chi[1] - box.chi[0] > 2 * math.pi + 1e-12:
        raise ParameterError("box side chi spans more than one turn (360 degrees)")


def parse_box_text(text: str, usage: str) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """``"A0,A1,B0,B1[,CHIMIN_DEG,CHIMAX_DEG]"`` as ``((A0, A1), (B0, B1), chi)``, chi in radians (default a full turn).

    ``usage`` is the error message's description of the expected text (``--box needs ...``).
    """
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (4, 6) or not all(math.isfinite(v) for v in values):
        raise ParameterError(f"{usage}, got {text!r}")
    chi = (math.radians(values[4]), math.radians(values[5])) if len(values) == 6 else (-math.pi, math.pi)
    return (values[0], values[1]), (values[2], values[3]), chi
