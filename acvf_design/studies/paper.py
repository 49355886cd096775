"""What the paper compares, shared by the reproduction (:mod:`~acvf_design.studies.reproduce`), the sensitivity
studies (:mod:`~acvf_design.studies.sensitivity`), the OCP gap and the report, so that none imports another for it.
"""

from __future__ import annotations

from acvf_design.sim.scenarios import scenario_names

#: The three laws the paper compares, in its order: the rows of Table I and the curves of Fig. 5.
FIG5_LAWS = ("proposed", "nelson", "arcsine")

#: The paper's scenarios in the order they are shown: the comparison of §V first, then the figures' cases.
PAPER_ORDER = ("table1", "parabola1", "parabola2", "polynomial1", "polynomial2")


def paper_scenarios() -> list[str]:
    """The shipped scenarios, those of :data:`PAPER_ORDER` first and in that order.

    Returns
    -------
    list of str
        Scenario names.

    Examples
    --------
    >>> paper_scenarios()[:3]
    ['table1', 'parabola1', 'parabola2']
    """
    names = scenario_names()
    return [n for n in PAPER_ORDER if n in names] + [n for n in names if n not in PAPER_ORDER]


__all__ = ["FIG5_LAWS", "PAPER_ORDER", "paper_scenarios"]
