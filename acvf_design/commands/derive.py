"""``acvf derive``: every term of a law on a path, printed, and the generated code written.

``--out DIR`` is written as a whole: the folder is built beside ``DIR`` (``.DIR.building-PID-*``, same file
system) and swapped in at the end (:func:`~acvf_design.fileio.replace_folder`), so a full disk or a kill
leaves ``DIR`` as it was, never part of a new folder. ``DIR`` may be new, empty, or an earlier ``acvf derive``
output (its ``derivation.md`` says so); files there that this run does not write (a build's binaries, notes)
are carried into the new folder. Any other non-empty folder is refused before anything is derived.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.options import PROPOSED, Choice, DirectionOption, JsonOption, LawOption, emit, value_of


class Frame(Choice):
    """The frame of the flight-stack code: x, y and course CCW from +x, or north, east and course CW from north."""

    xy = "xy"
    ned = "ned"


class Precision(Choice):
    """The C code's floating-point type (``float``: f-suffixed libm and literals)."""

    double = "double"
    float = "float"


def derive(
    expr: Annotated[
        str,
        typer.Option(
            "--path", help='Path y = f(x), e.g. "0.008*x**2"; or "implicit: PHI(x, y)" or "parametric: X(t), Y(t); t in [A, B]".'
        ),
    ],
    out: Annotated[Path | None, typer.Option("--out", help="Folder to write guidance.py, guidance.c, guidance.h, derivation.md.")] = None,
    law: LawOption = PROPOSED,
    direction: DirectionOption = None,
    path_param: Annotated[
        list[str] | None,
        typer.Option(
            "--path-param",
            metavar="NAME=DEFAULT",
            help="A path-family parameter, e.g. --path-param A=10 --path-param w=0.05 (repeatable); a run-time parameter of the code.",
        ),
    ] = None,
    frame: Annotated[
        Frame,
        typer.Option("--frame", case_sensitive=False, help="Frame of the flight-stack code: x, y, course CCW from +x; or north, east, course CW from north."),
    ] = Frame.xy,
    precision: Annotated[
        Precision, typer.Option("--precision", case_sensitive=False, help="C precision (float: f-suffixed libm and literals).")
    ] = Precision.double,
    prefix: Annotated[str, typer.Option("--prefix", help="Prefix of every C symbol, the file names and the include guard.")] = "acvf",
    bank_limit: Annotated[float | None, typer.Option("--bank-limit", help="Bank limit (deg) on phi_c, with a flag output when active; default none.")] = None,
    as_json: JsonOption = False,
) -> None:
    """Derive every term of a law on a path with SymPy, print them, and write the generated code and its test folder."""
    from acvf_design.codegen.flight import FlightOptions
    from acvf_design.laws.derive import derive as derive_law
    from acvf_design.laws.generate import generated_folder
    from acvf_design.paths import parse_path
    from acvf_design.workload import check_output_folder

    start = time.perf_counter()
    law, direction, frame, precision = value_of(law), value_of(direction), value_of(frame), value_of(precision)
    check_output_folder(out, "--out")  # a file, /proc/..., a read-only parent: refused before any work
    options = FlightOptions(frame=frame.strip().lower(), precision=precision.strip().lower(), prefix=prefix, bank_limit_deg=bank_limit)
    family = _family(path_param)
    spec = parse_path(expr, direction=direction, path_params=family)
    if out is not None:
        _check_replaceable(out)
    derivation = derive_law(spec, law)
    folder = generated_folder(derivation, options)
    files = folder.files
    written = [str(out / name) for name in files] if out is not None else []
    if out is not None:
        write_folder(out, files)
    elapsed = time.perf_counter() - start
    terms = derivation.as_text()
    payload = {
        "path": derivation.spec.text,
        "path_description": derivation.spec.describe(),
        "law": derivation.law.name,
        "parameters": {p.name: p.default for p in derivation.law.params},
        "path_parameters": {p.name: p.default for p in derivation.spec.family_params()},
        "frame": options.frame,
        "precision": options.precision,
        "prefix": options.prefix,
        "terms": terms,
        "files": written,
        "derive_time_s": round(elapsed, 4),
        "inputs": [s.name for s in derivation.program.inputs],
        "outputs": list(derivation.program.outputs),
        "curve": derivation.spec.report(),
        "peak_turn_rate": folder.peak_turn_rate,
        "warnings": list(folder.warnings),
    }
    width = max(len(key) for key in terms)
    lines = [
        f"path: {derivation.spec.describe()}",
        *derivation.spec.report_lines(),
        f"law:  {derivation.law.name} -- {derivation.law.title}",
        "",
    ]
    for term in derivation.terms:
        eq = f"  ({term.equation})" if term.equation else ""
        lines.append(f"  {term.key:<{width}} = {term.expr}{eq}")
    if written:
        lines += ["", "wrote " + ", ".join(written)]
    lines += [f"warning: {warning}" for warning in folder.warnings]
    emit(payload, as_json, "\n".join(lines))


def _family(items: list[str] | None) -> dict[str, float]:
    """``--path-param A=10 --path-param w=0.05`` as ``{name: default}``."""
    from acvf_design.errors import ParameterError

    out: dict[str, float] = {}
    for pair in items or []:
        name, sep, value = pair.partition("=")
        if not sep:
            raise ParameterError(f"--path-param takes NAME=DEFAULT, got {pair!r}")
        name = name.strip()
        if name in out:
            raise ParameterError(f"path parameter {name} is given twice")
        try:
            out[name] = float(value)
        except ValueError:
            raise ParameterError(f"path parameter {name} needs a number, got {value.strip()!r}") from None
    return out


#: The first line of an ``acvf derive`` folder's ``derivation.md``, and what its header says: the folder may be replaced.
_MARKER = re.compile(r"\A# Derivation: .*\n\nGenerated by acvf_design \S+ -- do not edit\.")


def is_derive_output(folder: Path) -> bool:
    """True when ``folder`` holds an ``acvf derive`` output (its ``derivation.md`` has the generated header).

    Parameters
    ----------
    folder
        The folder to look at.

    Returns
    -------
    bool
        Whether ``acvf derive --out folder`` may replace it.
    """
    try:
        with open(folder / "derivation.md", encoding="utf-8") as handle:
            head = handle.read(2000)
    except (OSError, UnicodeDecodeError):
        return False
    return _MARKER.match(head) is not None


def _check_replaceable(out: Path) -> None:
    """Refuse a non-empty ``out`` that is not an earlier ``acvf derive`` output (before any work)."""
    from acvf_design.errors import ParameterError
    from acvf_design.fileio import recover_folder

    target = Path(os.path.realpath(out))  # a link to a folder: the folder it points to is replaced
    recover_folder(target)  # an earlier swap cut off between its two renames
    try:
        occupied = target.is_dir() and any(target.iterdir())
    except OSError as exc:
        raise ParameterError(f"cannot read --out {out}: {exc.strerror or exc}") from None
    if occupied and not is_derive_output(target):
        raise ParameterError(f"--out {out} is a folder that does not hold acvf derive output; choose a new or empty folder")


def write_folder(out: Path, files: dict[str, str]) -> Path:
    """Write ``files`` as the folder ``out`` in one step: built beside it, then swapped in (see the module docstring).

    Parameters
    ----------
    out
        The target folder: missing, empty or an earlier ``acvf derive`` output.
    files
        ``{file name: text}``.

    Returns
    -------
    pathlib.Path
        The absolute target folder.

    Raises
    ------
    ParameterError
        When the folder cannot be written (``DIR`` is then as it was, and nothing is left beside it).
    """
    from acvf_design.errors import ParameterError
    from acvf_design.fileio import atomic_write_text, current_umask, remove_stale_builds, replace_folder

    target = Path(os.path.realpath(out))  # a link to a folder: the folder it points to is replaced
    _check_replaceable(out)
    remove_stale_builds(target)
    tmp: Path | None = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-{os.getpid()}-", dir=target.parent))
        for name, text in files.items():
            atomic_write_text(tmp / name, text)
        if target.is_dir():
            _carry_over(target, tmp, set(files))
        mode = target.stat().st_mode & 0o7777 if target.is_dir() else 0o777 & ~current_umask()
        os.chmod(tmp, mode)
        replace_folder(tmp, target)
    except OSError as exc:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise ParameterError(f"cannot write --out {out}: {_reason(exc)}") from None
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def _reason(exc: OSError) -> str:
    """The system's words for ``exc`` (``No space left on device``), also for an ``OSError(errno.ENOSPC)`` made with the number alone."""
    if exc.strerror:
        return exc.strerror
    number = exc.errno if exc.errno is not None else (exc.args[0] if exc.args and isinstance(exc.args[0], int) else None)
    return os.strerror(number) if number is not None else str(exc) or type(exc).__name__


def _carry_over(old: Path, new: Path, written: set[str]) -> None:
    """Hard-link (or copy) into ``new`` what ``old`` holds beside the generated files: an earlier run kept them too."""

    def link(src: str, dst: str) -> None:
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)

    for entry in old.iterdir():
        if entry.name in written:
            continue
        if entry.is_symlink():
            os.symlink(os.readlink(entry), new / entry.name)
        elif entry.is_dir():
            shutil.copytree(entry, new / entry.name, symlinks=True, copy_function=link)
        else:
            link(str(entry), str(new / entry.name))


def register(app: typer.Typer) -> None:
    """Add ``acvf derive`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['derive']
    """
    app.command()(derive)


__all__ = ["Frame", "Precision", "is_derive_output", "register", "write_folder"]
