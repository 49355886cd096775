"""Render ``index.html`` and ``summary.md`` with jinja2 from the sections' blocks and ``results.json``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from acvf_design.report.section import Section
from acvf_design.report.tables import Cell, fmt, resolve


def _environment(autoescape: bool) -> Any:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("acvf_design.report", "templates"),
        autoescape=autoescape,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["fmt"] = fmt
    env.tests["cell"] = lambda value: isinstance(value, Cell)
    env.globals["at"] = lambda results, key: resolve(results, key)
    return env


def render_html(results: dict[str, Any], sections: Sequence[Section]) -> str:
    """The page: every section's blocks, with the report's header and table of contents."""
    return _environment(True).get_template("index.html.j2").render(results=results, sections=sections, report=results["report"])


def render_summary(results: dict[str, Any]) -> str:
    """The short Markdown summary: what reproduces, the Table I gap, the stability verdicts, failures, run time."""
    return _environment(False).get_template("summary.md.j2").render(results=results, report=results["report"], r=results)


__all__ = ["render_html", "render_summary"]
