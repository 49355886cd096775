"""The registry of guidance laws, each defined once through :class:`~acvf_design.laws.base.Law`."""

from __future__ import annotations

from acvf_design.errors import ParameterError
from acvf_design.laws.base import REQUIRED_OUTPUTS, Law
from acvf_design.laws.carrot import CarrotLaw
from acvf_design.laws.gvf import GvfLaw
from acvf_design.laws.l1 import L1Law
from acvf_design.laws.lqr import LqrLaw
from acvf_design.laws.npfg import NpfgLaw
from acvf_design.laws.sliding_mode import ArcsineLaw, NelsonLaw, ProposedLaw, ProposedSignLaw, SlidingModeLaw

_LAWS: dict[str, type[Law]] = {
    cls.name: cls for cls in (ProposedLaw, ProposedSignLaw, NelsonLaw, ArcsineLaw, L1Law, NpfgLaw, GvfLaw, LqrLaw, CarrotLaw)
}


def register(cls: type[Law]) -> type[Law]:
    """Add a law class to the registry (usable as a decorator)."""
    _LAWS[cls.name] = cls
    return cls


def law_names() -> list[str]:
    """Names of every registered law."""
    return list(_LAWS)


def get_law(name: str) -> Law:
    """The law called ``name``; an unknown name is a :class:`ParameterError` listing the known ones."""
    try:
        return _LAWS[name]()
    except KeyError:
        raise ParameterError(f"unknown law {name!r}; known laws: {', '.join(_LAWS)}") from None


__all__ = ["REQUIRED_OUTPUTS", "Law", "SlidingModeLaw", "get_law", "law_names", "register"]
