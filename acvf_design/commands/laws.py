"""``acvf laws``: the registered guidance laws with their parameters, defaults and sources."""

from __future__ import annotations

import typer

from acvf_design.commands.options import JsonOption, emit


def laws(as_json: JsonOption = False) -> None:
    """List the guidance laws with their parameters, defaults and sources."""
    from acvf_design.laws import get_law, law_names

    rows = []
    for name in law_names():
        law = get_law(name)
        rows.append(
            {
                "name": law.name,
                "title": law.title,
                "citation": law.citation,
                "reconstruction": law.reconstruction,
                "parameters": [
                    {"name": p.name, "default": p.default, "description": p.description, "source": p.source} for p in law.params
                ],
            }
        )
    text = []
    for row in rows:
        flag = "  [reconstruction]" if row["reconstruction"] else ""
        text.append(f"{row['name']}: {row['title']}{flag}")
        for p in row["parameters"]:
            text.append(f"    {p['name']} = {p['default']:g}  {p['description']} ({p['source']})")
    emit({"laws": rows}, as_json, "\n".join(text))


def register(app: typer.Typer) -> None:
    """Add ``acvf laws`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['laws']
    """
    app.command()(laws)


__all__ = ["register"]
