"""What a user's aircraft folder may not ask JSBSim to do: write files, open sockets, load other aircraft.

JSBSim acts on more than the flight model in an aircraft XML. An ``<output>`` directive (``type`` CSV,
TABULAR, SOCKET, FLIGHTGEAR, ..., or ``<output file=...>`` naming a directives file) makes it write a file
anywhere it is told or connect to a host; an ``<input>`` directive makes it listen on a port; a ``<child>``
loads another aircraft (and ends the process when its ``<location>`` is missing). A document type
declaration can pull other files into the XML or expand entities without bound.

:func:`scan_aircraft_folder` reads ``FOLDER/FOLDER.xml`` and every file it includes (any element with a
``file=`` attribute, resolved where JSBSim looks: the aircraft folder, its ``Systems/`` and ``Engines/``,
the engine folder and JSBSim's own ``systems/``; JSBSim's own files are not read), with a parser that
resolves no entities, and refuses the folder in one line naming the element, the file and the line. An ``<output>`` or ``<input>`` with neither
attributes nor children is a flight-control component's port (``<output>fcs/elevator-pos-rad</output>``)
and is allowed.
"""

from __future__ import annotations

import os
import xml.parsers.expat as expat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from acvf_design.errors import ParameterError

#: Most files one aircraft may include (the bundled ones include a few).
MAX_FILES = 500
#: Largest XML file read, bytes (the largest bundled aircraft file is about 1 MB).
MAX_FILE_BYTES = 32_000_000
#: Elements that make JSBSim write, connect or listen, with what they would do.
DIRECTIVES = {
    "output": "would make JSBSim write files or open sockets",
    "input": "would make JSBSim listen on a socket",
}
#: Elements of the aircraft file's top level that load another aircraft.
LOADERS = {"child": "would make JSBSim load another aircraft"}


@dataclass(frozen=True)
class _Where:
    """An element found in a file: its name, attributes and line."""

    name: str
    attrs: tuple[tuple[str, str], ...]
    line: int

    def tag(self) -> str:
        shown = " ".join(f'{k}="{v}"' for k, v in self.attrs)
        text = f"<{self.name}{' ' + shown if shown else ''}>"
        return text if len(text) <= 300 else text[:296] + "...>"


class _Refused(Exception):
    """Raised inside the parser's handlers to stop at the first refused element."""

    def __init__(self, where: _Where, why: str) -> None:
        super().__init__(why)
        self.where = where
        self.why = why


def _xml_name(name: str) -> str:
    """JSBSim's rule for an included file's name: ``.xml`` is added unless the name already ends with it."""
    return name if name.endswith(".xml") else name + ".xml"


def include_candidates(ref: str, element: str, folder: Path, engine_dir: Path, systems_dir: Path) -> list[Path]:
    """Where JSBSim looks for ``<element file="ref">`` included from an aircraft in ``folder``, in its order.

    Parameters
    ----------
    ref
        The ``file`` attribute.
    element
        The including element's name (``system``, ``engine``, ``thruster``, ...).
    folder
        The aircraft folder.
    engine_dir, systems_dir
        JSBSim's engine and systems folders for this load.

    Returns
    -------
    list of pathlib.Path
        The candidate files, first match first.

    Examples
    --------
    >>> [p.as_posix() for p in include_candidates("Prop", "thruster", Path("/a/X"), Path("/j/engine"), Path("/j/systems"))]
    ['/a/X/Prop.xml', '/a/X/Engines/Prop.xml', '/j/engine/Prop.xml']
    """
    name = Path(_xml_name(ref))
    if name.is_absolute():
        return [name]
    if element in ("engine", "thruster", "tank"):
        roots: Sequence[Path] = (folder, folder / "Engines", engine_dir)
    elif element == "system":
        roots = (folder, folder / "Systems", systems_dir)
    else:  # aerodynamics, mass_balance, ... : JSBSim's model loader looks in the aircraft folder; look wider
        roots = (folder, folder / "Systems", folder / "Engines", systems_dir, engine_dir)
    return [root / name for root in roots]


def _scan_file(path: Path, top: bool, directives: dict[str, str]) -> list[tuple[str, str]]:
    """The ``(element, file)`` includes of one XML file; raises :class:`_Refused` at a refused element."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ParameterError(f"{path} is {size / 1e6:.3g} MB, above the {MAX_FILE_BYTES / 1e6:g} MB an aircraft file may have")
    data = path.read_bytes()
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[_Where] = []
    includes: list[tuple[str, str]] = []

    def here(name: str, attrs: dict[str, str] | None = None) -> _Where:
        return _Where(name, tuple((attrs or {}).items()), parser.CurrentLineNumber)

    def doctype(name: str, *_args: object) -> None:
        raise _Refused(here("!DOCTYPE " + name), "declares a document type, which can pull other files into the XML")

    def entity(name: str, *_args: object) -> None:
        raise _Refused(here("!ENTITY " + name), "declares an entity, which can pull other files into the XML")

    def start(name: str, attrs: dict[str, str]) -> None:
        where = here(name, attrs)
        if stack and stack[-1].name in directives:  # a directive with children (<output><property>...)
            raise _Refused(stack[-1], directives[stack[-1].name])
        if name in directives and (attrs or len(stack) == 1):
            raise _Refused(where, directives[name])
        if top and name in LOADERS and len(stack) == 1:
            raise _Refused(where, LOADERS[name])
        if "file" in attrs:
            includes.append((name, attrs["file"]))
        stack.append(where)

    def end(_name: str) -> None:
        stack.pop()

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise ParameterError(f"{path} is not well-formed XML (line {exc.lineno}: {expat.ErrorString(exc.code)})") from None
    return includes


def scan_aircraft_folder(
    folder: str | os.PathLike[str],
    engine_dir: str | os.PathLike[str],
    systems_dir: str | os.PathLike[str],
    trusted: Sequence[str | os.PathLike[str]] = (),
    *,
    allow_outputs: bool = False,
) -> int:
    """Refuse an aircraft folder whose XML (or a file it includes) would make JSBSim write, connect or listen.

    Parameters
    ----------
    folder
        The aircraft folder; JSBSim loads ``FOLDER/FOLDER.xml``.
    engine_dir
        The engine folder JSBSim is given for this load.
    systems_dir
        JSBSim's systems folder.
    trusted
        Folders of JSBSim's own files (its ``engine/`` and ``systems/``): files included from there are not read.
    allow_outputs
        Let ``<output>`` directives pass (for JSBSim's own models, whose outputs are sent to the null device
        once loaded); ``<input>`` and ``<child>`` are refused all the same.

    Returns
    -------
    int
        The number of files read.

    Raises
    ------
    ParameterError
        Naming the element, the file and its line: an ``<output>`` or ``<input>`` directive, a ``<child>``
        aircraft, a document type or entity declaration; or a file that is not well-formed XML, too large,
        unreadable, or more included files than :data:`MAX_FILES`.
    """
    folder = Path(folder)
    label = str(folder)
    pending = [folder / f"{folder.name}.xml"]
    seen: set[Path] = set()
    own = [Path(t).resolve() for t in trusted]
    directives = {k: v for k, v in DIRECTIVES.items() if not (allow_outputs and k == "output")}
    while pending:
        path = pending.pop()
        real = path.resolve()
        if real in seen:
            continue
        seen.add(real)
        if len(seen) > MAX_FILES:
            raise ParameterError(f"aircraft folder {label}: includes more than {MAX_FILES} files")
        try:
            includes = _scan_file(path, len(seen) == 1, directives)
        except _Refused as refused:
            w = refused.where
            raise ParameterError(f"aircraft folder {label}: {w.tag()} in {_shown(path, folder)} (line {w.line}) {refused.why}; remove it") from None
        except OSError as exc:
            raise ParameterError(f"aircraft folder {label}: cannot read {_shown(path, folder)} ({exc.strerror or exc})") from None
        except ParameterError as exc:
            raise ParameterError(f"aircraft folder {label}: {exc}") from None
        for element, ref in includes:
            found = next((p for p in include_candidates(ref, element, folder, Path(engine_dir), Path(systems_dir)) if p.is_file()), None)
            if found is not None and not any(found.resolve().is_relative_to(t) for t in own):
                pending.append(found)  # a file JSBSim cannot find is its own error, reported when it loads
    return len(seen)


def _shown(path: Path, folder: Path) -> str:
    """``path`` as the user sees it: under the aircraft folder's parent when inside it."""
    try:
        return str(Path(folder.name) / path.relative_to(folder))
    except ValueError:
        return str(path)


__all__ = ["DIRECTIVES", "LOADERS", "MAX_FILES", "MAX_FILE_BYTES", "include_candidates", "scan_aircraft_folder"]
