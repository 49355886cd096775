"""The Jinja2 environment that renders every generated file."""

from __future__ import annotations

from functools import lru_cache

import jinja2

from acvf_design.codegen.printers import _float_literal


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """Templates from ``acvf_design/codegen/templates`` with strict undefined names."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("acvf_design.codegen", "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["float_literal"] = _float_literal
    return env


def render(template: str, **context: object) -> str:
    """Render ``template`` with ``context``."""
    return environment().get_template(template).render(**context)
