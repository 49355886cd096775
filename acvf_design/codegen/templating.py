"""The Jinja2 environment that renders every generated file."""

from __future__ import annotations

from functools import lru_cache

import jinja2

from acvf_design.codegen.common import float_literal

#: The backend folders that hold templates.
BACKENDS = ("python", "c99", "c_kernel", "numba_kernel")


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """Templates from each backend's ``templates/`` folder, with strict undefined names (template names are unique)."""
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader([jinja2.PackageLoader(f"acvf_design.codegen.{backend}", "templates") for backend in BACKENDS]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["float_literal"] = float_literal
    return env


def render(template: str, **context: object) -> str:
    """Render ``template`` with ``context``."""
    return environment().get_template(template).render(**context)
