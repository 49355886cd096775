"""The comparison report (``acvf report``): one HTML page, its figures, ``results.json`` and a Markdown summary.

:func:`build_report` runs the sections -- Reproduction, Baselines, Optimality gap, Stability, General
curves, Generated code, Provenance -- each from the package's own studies (nothing is re-implemented
here), and writes the folder atomically (see :mod:`acvf_design.report.build` for the failure design).
"""

from __future__ import annotations

from acvf_design.report.build import SECTIONS, ReportOutcome, build_report, check_out, is_report
from acvf_design.report.config import DEFAULT, QUICK, ReportOptions, Settings, UserCase
from acvf_design.report.tables import fmt, resolve

__all__ = [
    "DEFAULT",
    "QUICK",
    "SECTIONS",
    "ReportOptions",
    "ReportOutcome",
    "Settings",
    "UserCase",
    "build_report",
    "check_out",
    "fmt",
    "is_report",
    "resolve",
]
