"""The ``acvf`` command line (typer). Every command takes ``--json``; bad input is one line and exit 2.

Each command lives in its own module of :mod:`acvf_design.commands` and delegates to the package;
:data:`COMMANDS` lists them. With ``--json`` an error is also a JSON object ``{"error": ..., "kind": ...}``
on stdout (``kind``: the :mod:`acvf_design.errors` class, ``UsageError`` for the command line's own
refusals, ``OSError``, ``InternalError``), unless the command printed its result object before it failed.
"""

from __future__ import annotations

import errno
import json
import os
import re
import sys
import warnings
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand

from acvf_design.commands import bench, compare, derive, fly, identify, laws, ocp, report, simulate, study, sweep, tune, verify
from acvf_design.commands.options import NumberListCommand, take_printed_json
from acvf_design.errors import AcvfError
from acvf_design.version import __version__

app = typer.Typer(
    name="acvf",
    help=(
        "Design and check arccosine vector-field path-following guidance for UAVs.\n\n"
        'Paths are typed as expressions in x, e.g. "0.008*x**2" (y = f(x), flown toward +x). '
        "Angles on the command line are in degrees; --wind SPEED DIR is the direction the air moves toward."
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


#: Every command, in the order ``acvf --help`` lists them; each module's ``register(app)`` adds its own.
COMMANDS = (report, derive, simulate, fly, identify, compare, ocp, tune, verify, sweep, study, bench, laws)

for _module in COMMANDS:
    _module.register(app)
for _command in app.registered_commands:
    # every command also takes the comma form of its number options (--start=-100,-20,90)
    if _command.cls in (None, TyperCommand):
        _command.cls = NumberListCommand


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``acvf`` script: runs the app, turns user errors into one line and exit 2.

    NumPy's and SciPy's floating-point warnings (``RuntimeWarning``) are held while the command runs:
    dropped when it ends in a one-line error (they only led up to it), shown at the end otherwise. Every
    other warning is shown at once, unchanged. An ``OSError`` that escapes a command (a full disk during a
    write) is a one-line error too.

    Parameters
    ----------
    argv
        The command line after ``acvf`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 2 for a one-line error of the user's input (on stderr, and as
        ``{"error", "kind"}`` on stdout with ``--json``), 1 for an internal error or a command that
        reports a failure, 130 when interrupted.

    Examples
    --------
    >>> main(["--version", "laws"])  # doctest: +ELLIPSIS
    acvf_design ...
    0
    >>> main(["no-such-command"])  # the error line goes to stderr
    2
    """
    command = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else argv
    held: list[tuple[Any, ...]] = []
    with warnings.catch_warnings():
        show = warnings.showwarning

        def hold(message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None) -> None:
            if _numeric_warning(message, category, filename):
                held.append((message, category, filename, lineno, file, line))
            else:
                show(message, category, filename, lineno, file, line)

        warnings.showwarning = hold
        code, clean_error = _run(command, args)
        if not clean_error:
            for record in held:
                show(*record)
    return code


def _run(command: Any, args: list[str]) -> tuple[int, bool]:
    """Run ``command`` on ``args``: its exit status, and whether it ended in a one-line error of the user's input."""
    as_json = "--json" in (args[: args.index("--")] if "--" in args else args)
    take_printed_json()
    try:
        result = command.main(args=args, prog_name="acvf", standalone_mode=False)
    except AcvfError as exc:
        return _error(" ".join(str(exc).split()), type(exc).__name__, as_json), True
    except typer.Exit as exc:
        return int(exc.exit_code or 0), False
    except (typer.Abort, KeyboardInterrupt):
        typer.echo("acvf: interrupted", err=True)
        return 130, False
    except OSError as exc:
        if os.environ.get("ACVF_DEBUG"):
            raise
        return _error(os_error_line(exc), "OSError", as_json), True
    except Exception as exc:
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):  # click's usage errors
            return _error(" ".join(exc.format_message().split()), "UsageError", as_json), True
        if os.environ.get("ACVF_DEBUG"):
            raise
        message = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        _error(message, "InternalError", as_json, line=f"acvf: internal error: {message} (set ACVF_DEBUG=1 for a traceback)")
        return 1, False
    return (int(result or 0) if isinstance(result, int) else 0), False


def _error(message: str, kind: str, as_json: bool, line: str | None = None) -> int:
    """Print the one ``acvf: error:`` line (or ``line``) on stderr and, for ``--json``, the error object on stdout; exit status 2."""
    typer.echo(line or f"acvf: error: {message}", err=True)
    if as_json and not take_printed_json():  # a command that printed its result before failing keeps stdout one object
        typer.echo(json.dumps({"error": message, "kind": kind}, indent=2))
    return 2


#: Error numbers that only a write gives: the file named is one being written.
_WRITE_ERRNOS = {errno.ENOSPC, errno.EROFS, errno.EFBIG, getattr(errno, "EDQUOT", errno.ENOSPC)}
#: The temporary name :func:`acvf_design.fileio.atomic_write_bytes` writes through: ``.NAME.XXXXXXXX.tmp``.
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.[A-Za-z0-9_]{8}\.tmp$")


def os_error_line(exc: OSError) -> str:
    """``exc`` as the one line ``acvf: error:`` prints: ``cannot write FILE: STRERROR`` for a failed write.

    Parameters
    ----------
    exc
        The error that escaped a command.

    Returns
    -------
    str
        The message, without the ``acvf: error:`` prefix. A write through a temporary file names the file written.

    Examples
    --------
    >>> import errno
    >>> os_error_line(OSError(errno.ENOSPC, "No space left on device", "/data/.run.json.k2j4d9x1.tmp"))
    'cannot write /data/run.json: No space left on device'
    >>> os_error_line(OSError(errno.EACCES, "Permission denied", "/etc/acvf.toml"))
    '/etc/acvf.toml: Permission denied'
    """
    reason = exc.strerror or " ".join(str(exc).split()) or type(exc).__name__
    if not exc.filename:
        return f"cannot write: {reason}" if exc.errno in _WRITE_ERRNOS else f"{reason} ({type(exc).__name__})"
    path = Path(os.fsdecode(exc.filename))
    temporary = _TEMPORARY.match(path.name)
    if temporary:
        path = path.with_name(temporary.group("name"))
    if temporary or exc.errno in _WRITE_ERRNOS:
        return f"cannot write {path}: {reason}"
    return f"{path}: {reason}"


def _numeric_warning(message: Any, category: type[Warning], filename: str) -> bool:
    """True for a floating-point ``RuntimeWarning`` of NumPy or SciPy (raised in their code, or NumPy's "... encountered in ...")."""
    if not issubclass(category, RuntimeWarning):
        return False
    where = Path(filename).parts
    return "numpy" in where or "scipy" in where or " encountered in " in str(message)


__all__ = ["COMMANDS", "app", "main", "os_error_line"]


if __name__ == "__main__":
    sys.exit(main())
