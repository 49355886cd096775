"""The ``acvf`` command line (typer). Every command takes ``--json``; bad input is one line and exit 2.

Each command lives in its own module of :mod:`acvf_design.commands` and delegates to the package.
"""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from acvf_design.errors import AcvfError
from acvf_design.version import __version__

app = typer.Typer(
    name="acvf",
    help=(
        "Design and check arccosine vector-field path-following guidance for UAVs.\n\n"
        'Paths are typed as expressions in x, e.g. "0.008*x**2" (y = f(x), flown toward +x). '
        "Angles on the command line are in degrees; wind SPEED,DIR is the direction the air moves toward."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.", is_eager=True)] = False,
) -> None:
    if version:
        typer.echo(f"acvf_design {__version__}")
        raise typer.Exit()


def _register_commands() -> None:
    """Add every command module in :mod:`acvf_design.commands` (each defines ``ORDER`` and ``register(app)``)."""
    import importlib
    import pkgutil

    from acvf_design import commands

    modules = []
    for info in pkgutil.iter_modules(commands.__path__):
        if info.name.startswith("_") or info.name in ("common", "cli"):
            continue
        modules.append(importlib.import_module(f"{commands.__name__}.{info.name}"))
    for module in sorted(modules, key=lambda m: (getattr(m, "ORDER", 100), m.__name__)):
        module.register(app)


_register_commands()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``acvf`` script: runs the app, turns user errors into one line and exit 2."""
    command = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else argv
    try:
        result = command.main(args=args, prog_name="acvf", standalone_mode=False)
    except AcvfError as exc:
        typer.echo(f"acvf: error: {' '.join(str(exc).split())}", err=True)
        return 2
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except (typer.Abort, KeyboardInterrupt):
        typer.echo("acvf: interrupted", err=True)
        return 130
    except Exception as exc:
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):  # click's usage errors
            typer.echo(f"acvf: error: {' '.join(exc.format_message().split())}", err=True)
            return 2
        if os.environ.get("ACVF_DEBUG"):
            raise
        typer.echo(f"acvf: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} (set ACVF_DEBUG=1 for a traceback)", err=True)
        return 1
    return int(result or 0) if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
