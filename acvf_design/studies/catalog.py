"""Every study, by name: importing this module imports each study module, which registers its studies.

The table itself is :data:`acvf_design.studies.registry.STUDIES`; this module makes it complete and runs a
study by name (:func:`run_study`), or from the command line of the thin scripts in ``studies/``
(:func:`study_main`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from acvf_design.studies import general_curves, montecarlo_laws, ocp_gap, reproduce, sensitivity, sixdof, tuned
from acvf_design.studies.registry import STUDIES, StudyResult, write_study

#: The modules whose studies are registered (imported above for that).
STUDY_MODULES = (reproduce, sensitivity, ocp_gap, general_curves, sixdof, tuned, montecarlo_laws)


def study_names() -> list[str]:
    """Names of every study (reproduction, sensitivity, OCP gap, general curves), module by module as in :data:`STUDY_MODULES`."""
    order = [module.__name__ for module in STUDY_MODULES]
    return sorted(STUDIES, key=lambda name: order.index(STUDIES[name].__module__) if STUDIES[name].__module__ in order else len(order))


def get_study(name: str) -> Callable[..., StudyResult]:
    """The function of study ``name``; an unknown name is a :class:`~acvf_design.errors.ParameterError` listing the known ones."""
    from acvf_design.errors import ParameterError

    if name not in STUDIES:
        raise ParameterError(f"unknown study {name!r}; known studies: {', '.join(study_names())}")
    return STUDIES[name]


def run_study(name: str, out: str | Path | None = None, **options: Any) -> StudyResult:
    """Run study ``name`` with ``options`` (e.g. ``duration``) and, given ``out``, write its files there."""
    result = get_study(name)(**options)
    if out is not None:
        result.write(out)
    return result


def study_main(name: str, argv: Sequence[str] | None = None) -> int:
    """Command line of the thin scripts in ``studies/``: ``--out DIR [--duration S] [--dt S]``; returns the exit status.

    Bad input is one line on stderr and exit status 2 (never a traceback). The command line only writes files, so it
    draws with matplotlib's Agg backend.
    """
    import argparse

    import matplotlib

    parser = argparse.ArgumentParser(prog=f"{name}.py", description=(get_study(name).__doc__ or "").split("\n")[0])
    parser.add_argument("--out", required=True, help="folder for the figures and data files")
    parser.add_argument("--duration", type=float, default=None, help="override the horizon (s), e.g. a short run")
    parser.add_argument("--dt", type=float, default=None, help="override the RK4 step (s)")
    args = parser.parse_args(argv)
    options = {key: value for key, value in (("duration", args.duration), ("dt", args.dt)) if value is not None}
    matplotlib.use("Agg")  # a script only writes figures to files
    return write_study(name, lambda: run_study(name, **options), args.out)


__all__ = ["STUDY_MODULES", "get_study", "run_study", "study_main", "study_names"]
