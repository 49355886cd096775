"""Every study by name, and the module that registers it: what ``acvf study NAME`` runs.

:data:`CATALOG` names each study and its module without importing it, so listing the studies is cheap; a
study's module is imported (and so registers its function in :data:`acvf_design.studies.registry.STUDIES`)
when the study is asked for (:func:`get_study`, :func:`run_study`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from acvf_design.studies.registry import STUDIES, StudyResult

#: Every study: ``{name: module of acvf_design.studies that registers it}``, in the order ``acvf study --list`` shows.
CATALOG: dict[str, str] = {
    "table1": "reproduce",
    "fig3_parabolic": "reproduce",
    "fig4_polynomial": "reproduce",
    "fig5_comparison": "reproduce",
    "sensitivity_nelson": "sensitivity",
    "sensitivity_chattering": "sensitivity",
    "sensitivity_horizon": "sensitivity",
    "sensitivity_effort_definition": "sensitivity",
    "sensitivity_arcsine": "sensitivity",
    "ocp_gap": "ocp_gap",
    "general_curves": "general_curves",
    "sixdof_table1": "sixdof",
    "sixdof_sec6": "sixdof",
    "tuned": "tuned",
    "montecarlo_laws": "montecarlo_laws",
    "wind_envelope": "wind_envelope",
}


def study_names() -> list[str]:
    """Names of every study, in the order of :data:`CATALOG`.

    Returns
    -------
    list of str
        The study names.

    Examples
    --------
    >>> study_names()[:2]
    ['table1', 'fig3_parabolic']
    """
    return list(CATALOG)


def get_study(name: str) -> Callable[..., StudyResult]:
    """The function of study ``name`` (its module imported on first use).

    Parameters
    ----------
    name
        A name of :data:`CATALOG`.

    Returns
    -------
    callable
        The study: keyword options in, a :class:`~acvf_design.studies.registry.StudyResult` out.

    Raises
    ------
    ParameterError
        For an unknown name (the message lists the known ones).

    Examples
    --------
    >>> get_study("table1").__name__
    'table1'
    """
    from acvf_design.errors import ParameterError

    if name not in CATALOG:
        raise ParameterError(f"unknown study {name!r}; known studies: {', '.join(study_names())}")
    importlib.import_module(f"acvf_design.studies.{CATALOG[name]}")
    return STUDIES[name]


def run_study(name: str, out: str | Path | None = None, **options: Any) -> StudyResult:
    """Run study ``name`` with ``options`` and, given ``out``, write its files there.

    Parameters
    ----------
    name
        A name of :data:`CATALOG`.
    out
        Folder for the study's data files and figures (None: write nothing).
    **options
        The study's keyword options (e.g. ``duration``).

    Returns
    -------
    StudyResult
        What the study produced.

    Examples
    --------
    >>> result = run_study("fig4_polynomial", duration=0.2)
    >>> sorted(result.figures)
    ['fig4_polynomial']
    >>> result.close()
    """
    result = get_study(name)(**options)
    if out is not None:
        result.write(out)
    return result


__all__ = ["CATALOG", "get_study", "run_study", "study_names"]
