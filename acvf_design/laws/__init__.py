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
    """Add a law class to the registry under its ``name`` (usable as a decorator).

    A class with the name of a registered law replaces it.

    Parameters
    ----------
    cls
        A :class:`~acvf_design.laws.base.Law` subclass with its class attributes set.

    Returns
    -------
    type
        ``cls`` itself, so that ``@register`` leaves the decorated class unchanged.

    Examples
    --------
    >>> from acvf_design.laws.carrot import CarrotLaw
    >>> register(CarrotLaw) is CarrotLaw, type(get_law("carrot")).__name__
    (True, 'CarrotLaw')
    """
    _LAWS[cls.name] = cls
    return cls


def law_names() -> list[str]:
    """Names of every registered law, in the order ``acvf laws`` lists them.

    Returns
    -------
    list of str
        The names :func:`get_law` takes.

    Examples
    --------
    >>> law_names()[:3]
    ['proposed', 'proposed-sign', 'nelson']
    """
    return list(_LAWS)


def get_law(name: str) -> Law:
    """The law called ``name``, in any case (``L1`` is ``l1``).

    Parameters
    ----------
    name
        A registered law's name (:func:`law_names`), surrounding spaces and case ignored.

    Returns
    -------
    Law
        A new instance of the law.

    Raises
    ------
    ParameterError
        For an unknown name, listing the known ones.

    Examples
    --------
    >>> law = get_law("proposed")
    >>> law.name, [p.name for p in law.params][:3]
    ('proposed', ['k', 'eta', 'eps'])
    >>> get_law("L1").name
    'l1'
    """
    cls = _LAWS.get(name) or {key.casefold(): law for key, law in _LAWS.items()}.get(str(name).strip().casefold())
    if cls is None:
        raise ParameterError(f"unknown law {name!r}; known laws: {', '.join(_LAWS)}")
    return cls()


__all__ = ["REQUIRED_OUTPUTS", "Law", "SlidingModeLaw", "get_law", "law_names", "register"]
