"""The Jinja2 environment that renders every generated file."""

from __future__ import annotations

from functools import lru_cache

import jinja2

from acvf_design.codegen.straight_line import float_literal

#: The packages whose ``templates/`` folder holds templates: the kernels' and Python modules', and the C99 project's.
TEMPLATE_PACKAGES = ("acvf_design.codegen", "acvf_design.codegen.c99")


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """The Jinja2 environment over :data:`TEMPLATE_PACKAGES`: strict undefined names, no escaping, a ``float_literal`` filter.

    Template names are unique across the folders. Built once per process.

    Returns
    -------
    jinja2.Environment
        The environment.

    Examples
    --------
    >>> "guidance.py.j2" in environment().list_templates()
    True
    """
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader([jinja2.PackageLoader(package, "templates") for package in TEMPLATE_PACKAGES]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["float_literal"] = float_literal
    return env


def render(template: str, **context: object) -> str:
    """The text of ``template`` filled in from ``context``.

    Parameters
    ----------
    template
        A file name in one of the ``templates/`` folders (e.g. ``"guidance.c.j2"``).
    **context
        The template's variables; a name the template uses and ``context`` lacks is an error.

    Returns
    -------
    str
        The rendered text.

    Raises
    ------
    jinja2.UndefinedError
        For a variable the template uses that ``context`` does not give.

    Examples
    --------
    >>> from jinja2 import UndefinedError
    >>> try:
    ...     render("guidance.py.j2")
    ... except UndefinedError as exc:
    ...     print(type(exc).__name__)
    UndefinedError
    """
    return environment().get_template(template).render(**context)


__all__ = ["TEMPLATE_PACKAGES", "environment", "render"]
