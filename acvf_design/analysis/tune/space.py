"""The gain space a law is tuned over: which parameters, their bounds, searched in log space.

Each law tuned here has its own bounds (:data:`BOUNDS`: wide ranges around the published or
flight-stack defaults, in the parameter's unit); any other law is tuned over every positive gain it
declares, from 1/20 to 20 times its default. The course-model constant α (it cancels from χ̇), the
wind estimate of NPFG (set to the true wind) and L1's capture angle (a geometric clip, not a gain) are
never tuned. The optimiser searches log10 of each gain, so a decade of k costs the same as a decade of η.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.laws import Law, get_law

#: Law parameters that are never tuned (see the module docstring).
FIXED = ("alpha", "w_x", "w_y", "capture")

#: Bounds (low, high) of each tuned gain, per law, in the parameter's own unit.
BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    # k (1/m), eta (rad/s), eps (rad): eps beyond pi is a purely linear command
    "proposed": {"k": (0.005, 2.0), "eta": (0.05, 20.0), "eps": (0.01, 10.0)},
    "proposed-sign": {"k": (0.005, 2.0), "eta": (0.05, 20.0)},
    "arcsine": {"k": (0.005, 2.0), "eta": (0.05, 20.0), "eps": (0.01, 10.0)},
    # chi_inf (rad) must stay within (0, pi/2] (Nelson et al.)
    "nelson": {"k": (0.005, 2.0), "chi_inf": (0.2, math.pi / 2), "kappa": (0.05, 20.0), "eps": (0.01, 10.0)},
    # period (s), damping (-): PX4 NPFG_PERIOD / NPFG_DAMPING, ArduPilot NAVL1_PERIOD / NAVL1_DAMPING
    "npfg": {"period": (1.0, 60.0), "damping": (0.2, 2.0)},
    "l1": {"period": (2.0, 60.0), "damping": (0.3, 2.0)},
    # k_e (1/m on the raw level set), k_n (1/s)
    "gvf": {"k_e": (0.001, 5.0), "k_n": (0.05, 20.0)},
}

#: Fallback span of a gain with no bounds above: default / SPAN to default * SPAN.
SPAN = 20.0


@dataclass(frozen=True)
class GainSpace:
    """The tuned gains of one law and their bounds; vectors are log10 of the gains, in :attr:`names` order.

    Parameters
    ----------
    law
        The law's registered name.
    names
        The tuned parameters, in the law's order.
    lower
        Lower bound of each gain (its own unit).
    upper
        Upper bound of each gain.
    defaults
        The law's defaults of every tuned gain: the paper's (or the flight stack's) values.

    Examples
    --------
    >>> space = GainSpace("mine", ("k",), (0.01,), (1.0,), (0.1,))
    >>> space.log_bounds, space.vector({"k": 10.0})
    ([(-2.0, 0.0)], array([0.]))
    """

    law: str
    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    defaults: tuple[float, ...]

    def __repr__(self) -> str:
        spans = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, lo, hi in zip(self.names, self.lower, self.upper, strict=True))
        return f"GainSpace({self.law!r}: {spans})"

    @property
    def log_bounds(self) -> list[tuple[float, float]]:
        """The optimiser's bounds: (log10 low, log10 high) per gain."""
        return [(math.log10(lo), math.log10(hi)) for lo, hi in zip(self.lower, self.upper, strict=True)]

    def gains(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """Gains from log10 vectors ``z`` of shape ``(len(names),)`` or ``(len(names), m)``: name -> value(s).

        Parameters
        ----------
        z
            log10 vectors, ``(len(names),)`` or ``(len(names), m)``.

        Returns
        -------
        dict
            ``{name: value(s)}``.
        """
        z = np.asarray(z, dtype=float)
        return {name: np.power(10.0, z[i]) for i, name in enumerate(self.names)}

    def vector(self, gains: Mapping[str, float]) -> np.ndarray:
        """log10 vector of ``gains`` (missing names take the defaults), clipped into the bounds.

        Parameters
        ----------
        gains
            ``{name: value}``; missing names take the defaults.

        Returns
        -------
        numpy.ndarray
            The log10 vector.
        """
        values = [float(gains.get(n, d)) for n, d in zip(self.names, self.defaults, strict=True)]
        z = np.log10(values)
        lo, hi = np.array(self.log_bounds).T
        return np.clip(z, lo, hi)

    def default_gains(self) -> dict[str, float]:
        """The law's own defaults of the tuned gains."""
        return dict(zip(self.names, self.defaults, strict=True))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "law": self.law,
            "search": "log10 of each gain",
            "gains": {
                n: {"low": lo, "high": hi, "default": d}
                for n, lo, hi, d in zip(self.names, self.lower, self.upper, self.defaults, strict=True)
            },
        }


def gain_space(law: Law | str, bounds: Mapping[str, tuple[float, float]] | None = None, only: Sequence[str] | None = None) -> GainSpace:
    """The :class:`GainSpace` of ``law``: :data:`BOUNDS` (or the fallback span), overridden by ``bounds``.

    Parameters
    ----------
    law
        The law (a registered name or a :class:`~acvf_design.laws.Law`).
    bounds
        ``{name: (low, high)}`` replacing the bounds of those gains (0 < low < high).
    only
        Tune only these gains (the others stay at their defaults).

    Returns
    -------
    GainSpace
        The gains searched and their bounds.

    Raises
    ------
    ParameterError
        For a parameter the law does not have, one that is never tuned, bad bounds, or no gain left to tune.

    Examples
    --------
    >>> gain_space("proposed", only=["k"]).names
    ('k',)
    """
    law_obj = get_law(law) if isinstance(law, str) else law
    declared = {p.name: p for p in law_obj.params}
    table = dict(BOUNDS.get(law_obj.name, {}))
    for p in law_obj.params:
        if p.name not in table and p.name not in FIXED and p.constraint == "positive" and p.default > 0:
            table[p.name] = (p.default / SPAN, p.default * SPAN)
    for name, span in (bounds or {}).items():
        if name not in declared:
            raise ParameterError(f"law {law_obj.name!r} has no parameter {name!r}; it takes {', '.join(declared)}")
        if name in FIXED:
            raise ParameterError(f"{name} is not a gain that is tuned")
        table[name] = (float(span[0]), float(span[1]))
    if only is not None:
        unknown = [n for n in only if n not in table]
        if unknown:
            raise ParameterError(f"cannot tune {', '.join(unknown)} of law {law_obj.name!r}; tunable: {', '.join(table)}")
        table = {n: table[n] for n in only}
    names = tuple(p.name for p in law_obj.params if p.name in table)
    if not names:
        raise ParameterError(f"law {law_obj.name!r} has no gain to tune")
    for name in names:
        lo, hi = table[name]
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ParameterError(f"bounds of {name} must satisfy 0 < low < high, got [{lo:g}, {hi:g}]")
    return GainSpace(
        law=law_obj.name,
        names=names,
        lower=tuple(table[n][0] for n in names),
        upper=tuple(table[n][1] for n in names),
        defaults=tuple(float(declared[n].default) for n in names),
    )


__all__ = ["BOUNDS", "GainSpace", "gain_space"]
