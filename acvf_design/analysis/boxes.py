"""The sampled boxes of the verification: :class:`Box` over (x, e, chi) for y = f(x), :class:`CurveBox` over (x, y, chi) for curves.

Both are checked the same way (:func:`check_sides`) and parsed from the same ``--box`` text form
(:func:`parse_box_text`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.sim.limits import MAX_BOX_M  # largest |coordinate| of a box side, the same as of a start

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec

#: Margin (m, and fraction of the curve's size) the default curve box adds around the traced curve.
BOX_MARGIN_M, BOX_MARGIN_FRACTION = 20.0, 0.25


def check_sides(box: Any, names: Sequence[str]) -> None:
    """Check each side of a frozen box dataclass (two finite numbers, positive width) and store it as floats.

    The course side ``chi`` may span at most one turn; the others stay within ±:data:`MAX_BOX_M` m.

    Parameters
    ----------
    box
        The box (its sides are rewritten as float pairs).
    names
        The names of its sides.

    Raises
    ------
    ParameterError
        Naming the side that is malformed, of zero width or reversed.

    Examples
    --------
    >>> Box(x=(0, 1)).x  # Box checks its sides here
    (0.0, 1.0)
    """
    for name in names:
        side = getattr(box, name)
        if len(side) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in side):
            raise ParameterError(f"box side {name} needs two finite numbers, got {side!r}")
        lo, hi = float(side[0]), float(side[1])
        if name != "chi" and max(abs(lo), abs(hi)) > MAX_BOX_M:
            raise ParameterError(
                f"box side {name} = [{lo:g}, {hi:g}] reaches beyond ±{MAX_BOX_M:g} m, the largest box this verification takes"
            )
        if hi <= lo:
            what = "zero width" if hi == lo else "its upper end below its lower end"
            raise ParameterError(f"box side {name} = [{lo:g}, {hi:g}] has {what}")
        object.__setattr__(box, name, (lo, hi))
    if box.chi[1] - box.chi[0] > 2 * math.pi + 1e-12:
        raise ParameterError("box side chi spans more than one turn (360 degrees)")


def parse_box_text(text: str, usage: str) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """``"A0,A1,B0,B1[,CHIMIN_DEG,CHIMAX_DEG]"`` as ``((A0, A1), (B0, B1), chi)``, chi in radians (default a full turn).

    Parameters
    ----------
    text
        The comma-separated numbers.
    usage
        The error message's description of the expected text (``--box needs ...``).

    Returns
    -------
    tuple
        The two sides and the course range.

    Raises
    ------
    ParameterError
        For other than 4 or 6 finite numbers.

    Examples
    --------
    >>> parse_box_text("-100,100,-40,40,0,90", "--box needs XMIN,XMAX,EMIN,EMAX[,CHIMIN_DEG,CHIMAX_DEG]")
    ((-100.0, 100.0), (-40.0, 40.0), (0.0, 1.5707963267948966))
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


@dataclass(frozen=True)
class Box:
    """The sampled region of an explicit path: ranges of x (m), the tracking error e (m) and the course chi (rad).

    Every side must have positive width and stay within ±:data:`MAX_BOX_M` m; chi spans at most one turn.
    The sides are stored as pairs of floats.

    Attributes
    ----------
    x
        ``(x_lo, x_hi)``, the along-path coordinate in m.
    e
        ``(e_lo, e_hi)``, the signed tracking error in m.
    chi
        ``(chi_lo, chi_hi)``, the course in rad (default a full turn).

    Raises
    ------
    ParameterError
        Naming a side that is not two finite numbers, has zero width, is reversed or reaches beyond
        ±:data:`MAX_BOX_M` m, or a course side spanning more than one turn.

    Examples
    --------
    >>> box = Box(x=(-100, 100), e=(-20, 20))
    >>> box.bounds()[:2], box.full_circle
    ([(-100.0, 100.0), (-20.0, 20.0)], True)
    >>> Box(e=(5, 5))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: box side e = [5, 5] has zero width
    """

    x: tuple[float, float] = (-150.0, 150.0)
    e: tuple[float, float] = (-40.0, 40.0)
    chi: tuple[float, float] = (-math.pi, math.pi)

    def __post_init__(self) -> None:
        check_sides(self, ("x", "e", "chi"))

    @classmethod
    def from_text(cls, text: str) -> Box:
        """The box of ``--box`` text.

        Parameters
        ----------
        text
            ``"XMIN,XMAX,EMIN,EMAX"`` or ``"XMIN,XMAX,EMIN,EMAX,CHIMIN_DEG,CHIMAX_DEG"`` (degrees).

        Returns
        -------
        Box
            The box (chi a full turn when not given).

        Examples
        --------
        >>> Box.from_text("-100,100,-40,40").x
        (-100.0, 100.0)
        """
        return cls(*parse_box_text(text, "--box needs XMIN,XMAX,EMIN,EMAX[,CHIMIN_DEG,CHIMAX_DEG] (finite numbers)"))

    @property
    def full_circle(self) -> bool:
        """True when chi covers every course."""
        return self.chi[1] - self.chi[0] >= 2 * math.pi - 1e-12

    def bounds(self) -> list[tuple[float, float]]:
        """``[(x_lo, x_hi), (e_lo, e_hi), (chi_lo, chi_hi)]``."""
        return [self.x, self.e, self.chi]

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form (chi in radians and in degrees)."""
        return {"x": list(self.x), "e": list(self.e), "chi": list(self.chi), "chi_deg": [math.degrees(c) for c in self.chi]}


@dataclass(frozen=True)
class CurveBox:
    """The sampled region for a curve: ranges of x and y (m) and of the course chi (rad).

    Checked like :class:`Box`: every side of positive width, x and y within ±:data:`MAX_BOX_M` m, chi
    at most one turn; the sides are stored as pairs of floats.

    Attributes
    ----------
    x
        ``(x_lo, x_hi)`` in m.
    y
        ``(y_lo, y_hi)`` in m.
    chi
        ``(chi_lo, chi_hi)``, the course in rad (default a full turn).

    Raises
    ------
    ParameterError
        Naming a side that is malformed, of zero width or reversed, or reaching beyond ±:data:`MAX_BOX_M` m.

    Examples
    --------
    >>> box = CurveBox(x=(-50, 50), y=(-30, 30), chi=(0.0, 1.0))
    >>> box.bounds(), box.full_circle
    ([(-50.0, 50.0), (-30.0, 30.0), (0.0, 1.0)], False)
    """

    x: tuple[float, float]
    y: tuple[float, float]
    chi: tuple[float, float] = (-math.pi, math.pi)

    def __post_init__(self) -> None:
        check_sides(self, ("x", "y", "chi"))

    @classmethod
    def from_text(cls, text: str) -> CurveBox:
        """The box of ``--box`` text on a curve.

        Parameters
        ----------
        text
            ``"XMIN,XMAX,YMIN,YMAX"`` or ``"XMIN,XMAX,YMIN,YMAX,CHIMIN_DEG,CHIMAX_DEG"`` (degrees).

        Returns
        -------
        CurveBox
            The box (chi a full turn when not given).

        Examples
        --------
        >>> CurveBox.from_text("-50,50,-30,30").y
        (-30.0, 30.0)
        """
        return cls(*parse_box_text(text, "--box on a curve needs XMIN,XMAX,YMIN,YMAX[,CHIMIN_DEG,CHIMAX_DEG] (finite numbers)"))

    @classmethod
    def around(cls, spec: PathSpec) -> CurveBox:
        """The traced curve's bounding box grown by ``max(BOX_MARGIN_M, BOX_MARGIN_FRACTION × size)`` on every side.

        Parameters
        ----------
        spec
            A curve (its ``trace`` gives the points).

        Returns
        -------
        CurveBox
            The box, every course.
        """
        pts = spec.trace.points
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        margin = max(BOX_MARGIN_M, BOX_MARGIN_FRACTION * float(np.max(hi - lo)))
        return cls((float(lo[0] - margin), float(hi[0] + margin)), (float(lo[1] - margin), float(hi[1] + margin)))

    @property
    def full_circle(self) -> bool:
        """True when chi covers every course."""
        return self.chi[1] - self.chi[0] >= 2 * math.pi - 1e-12

    def bounds(self) -> list[tuple[float, float]]:
        """``[(x_lo, x_hi), (y_lo, y_hi), (chi_lo, chi_hi)]``."""
        return [self.x, self.y, self.chi]

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form (chi in radians and degrees)."""
        return {"x": list(self.x), "y": list(self.y), "chi": list(self.chi), "chi_deg": [math.degrees(c) for c in self.chi]}


__all__ = ["Box", "CurveBox"]
