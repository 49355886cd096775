"""The registry of guidance laws, each defined once through :class:`~acvf_design.laws.base.Law`."""

from __future__ import annotations

from ..errors import ParameterError
from .arcsine import ArcsineLaw
from .base import REQUIRED_OUTPUTS, Law, SlidingModeLaw
from .carrot import CarrotLaw
from .gvf import GvfLaw
from .l1 import L1Law
from .lqr import LqrLaw
from .nelson import NelsonLaw
from .npfg import NpfgLaw
from .proposed import ProposedLaw, ProposedSignLaw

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
