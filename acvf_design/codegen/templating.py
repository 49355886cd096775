"""The Jinja2 environment that renders every generated file."""

from __future__ import annotations

from functools import lru_cache

import jinja2

from acvf_design.codegen.straight_line import float_literal

#: The packages whose ``templates/`` folder holds templates: the kernels' and Python modules', and the C99 project's.
TEMPLATE_PACKAGES = ("acvf_design.codegen", "acvf_design.codegen.c99")


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """Templates from each of :data:`TEMPLATE_PACKAGES`, with strict undefined names (template names are unique)."""
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader([jinja2.PackageLoader(package, "templates") for package in TEMPLATE_PACKAGES]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["float_literal"] = float_literal
    return env


def render(template: str, **context: object) -> str:
    """The text of ``template`` (a file name in one of the ``templates/`` folders) filled in from ``context``."""
    return environment().get_template(template).render(**context)
