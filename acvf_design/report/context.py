"""What the section builders share: the options, the study sizes, the progress bar and the runs already flown."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acvf_design.report.config import ReportOptions, Settings


@dataclass
class Context:
    """Shared state of one report build.

    Attributes
    ----------
    options
        The request.
    folder
        The folder being built (a temporary folder beside the final one).
    comparisons
        :class:`~acvf_design.analysis.compare.Comparison` of each scenario flown by the Baselines section, by
        scenario name; later sections reuse these runs (e.g. as OCP warm starts) instead of flying them again.
    results
        The finished sections' entries of ``results.json``, by key.
    """

    options: ReportOptions
    folder: Path
    step: Callable[[str], None] = lambda _label: None
    comparisons: dict[str, Any] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)

    @property
    def settings(self) -> Settings:
        """The study sizes."""
        return self.options.settings

    @property
    def figures(self) -> Path:
        """The figures folder."""
        return self.folder / "figures"


__all__ = ["Context"]
