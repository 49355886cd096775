"""The airframes offered: JSBSim's bundled models that fly a guided path well, or a user's own aircraft folder.

JSBSim ships about sixty models and no small UAV; of the light aircraft, ``J3Cub`` (22–30 m/s), ``c172p``
and ``c172x`` (35–55 m/s) trim and fly with the default inner loop of
:mod:`acvf_design.sixdof.inner_loop`. A real UAV is an aircraft XML the user supplies: pass the folder
that holds ``NAME.xml`` (its engines in the folder's ``Engines/`` or the bundled ``engine/``).

**What a user's folder may not ask JSBSim to do.** JSBSim acts on more than the flight model in an
aircraft XML. An ``<output>`` directive (``type`` CSV, TABULAR, SOCKET, FLIGHTGEAR, ..., or
``<output file=...>`` naming a directives file) makes it write a file anywhere it is told or connect to a
host; an ``<input>`` directive makes it listen on a port; a ``<child>`` loads another aircraft (and ends
the process when its ``<location>`` is missing). A document type declaration can pull other files into
the XML or expand entities without bound. So before JSBSim loads a folder, :func:`scan_aircraft_folder`
reads ``FOLDER/FOLDER.xml`` and every file it includes (any element with a ``file=`` attribute, resolved
where JSBSim looks: the aircraft folder, its ``Systems/`` and ``Engines/``, the engine folder and JSBSim's
own ``systems/``; JSBSim's own files are not read), with a parser that resolves no entities, and refuses
the folder in one line naming the element, the file and the line. An ``<output>`` or ``<input>`` with
neither attributes nor children is a flight-control component's port (``<output>fcs/elevator-pos-rad</output>``)
and is allowed.

Whatever the model, JSBSim's outputs are switched off once it is loaded: a bundled model's own output
files (``c172x`` logs a CSV into JSBSim's data folder) go to the null device, and a user's model that
still declares one is refused before any output is opened.
"""

from __future__ import annotations

import contextlib
import os
import sys
import xml.parsers.expat as expat
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as root:
    ...     folder = Path(root) / "Glider"
    ...     folder.mkdir()
    ...     xml = folder / "Glider.xml"
    ...     _ = xml.write_text('<fdm_config name="Glider"><system file="Autopilot"/></fdm_config>')
    ...     _ = (folder / "Autopilot.xml").write_text("<system/>")
    ...     print(scan_aircraft_folder(folder, folder / "Engines", Path(root) / "systems"))
    ...     _ = xml.write_text('<fdm_config name="Glider"><output type="CSV" name="log.csv"/></fdm_config>')
    ...     try:
    ...         scan_aircraft_folder(folder, folder / "Engines", Path(root) / "systems")
    ...     except ParameterError as error:
    ...         print(str(error).replace(root, "ROOT"))
    2
    aircraft folder ROOT/Glider: <output type="CSV" name="log.csv"> in Glider/Glider.xml (line 1) would make JSBSim write files or open sockets; remove it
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
            raise ParameterError(
                f"aircraft folder {label}: {w.tag()} in {_shown(path, folder)} (line {w.line}) {refused.why}; remove it"
            ) from None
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


@dataclass(frozen=True)
class Airframe:
    """An airframe the toolkit offers.

    Attributes
    ----------
    name
        JSBSim model name.
    airspeeds
        ``(low, high)``: the airspeeds (m/s) it was checked to trim and track at.
    default_airspeed
        A cruise airspeed, m/s.
    description
        One line for people.

    Examples
    --------
    >>> cub = BUNDLED["J3Cub"]
    >>> cub.airspeeds, cub.default_airspeed
    ((22.0, 30.0), 25.0)
    """

    name: str
    airspeeds: tuple[float, float]
    default_airspeed: float
    description: str


#: The bundled models offered (each is checked to trim in wind and converge on a straight line by the tests).
BUNDLED: dict[str, Airframe] = {
    a.name: a
    for a in (
        Airframe("J3Cub", (22.0, 30.0), 25.0, "Piper J-3 Cub: a light, slow high-wing (the nearest bundled model to a small UAV)"),
        Airframe("c172p", (35.0, 55.0), 45.0, "Cessna 172P"),
        Airframe("c172x", (35.0, 55.0), 45.0, "Cessna 172 (the JSBSim test model)"),
    )
}


def root_dir() -> str:
    """JSBSim's data folder (the bundled ``aircraft/``, ``engine/``, ``systems/``)."""
    import jsbsim

    return str(jsbsim.get_default_root_dir())


def _engine_dir(folder: Path) -> Path:
    """The engine folder :func:`open_fdm` gives JSBSim for an aircraft in ``folder``."""
    return folder / "Engines" if (folder / "Engines").is_dir() else Path(root_dir()) / "engine"


def _own(root: Path) -> tuple[Path, Path]:
    """JSBSim's shared engine and systems folders (its own files, not a user's)."""
    return root / "engine", root / "systems"


def resolve_aircraft(aircraft: str) -> tuple[str, str | None]:
    """``(model name, aircraft folder's parent or None)`` for a bundled name or a user's aircraft folder.

    A folder is read first (:func:`scan_aircraft_folder`), with its engines where
    :func:`open_fdm` points JSBSim.

    Parameters
    ----------
    aircraft
        A bundled model's name, or the path of a folder holding ``NAME.xml`` (or of that file).

    Returns
    -------
    tuple
        The model name and the folder's parent (``None`` for a bundled model).

    Raises
    ------
    ParameterError
        For a name that is neither a bundled model nor a folder holding ``NAME.xml``, or a folder whose XML
        would make JSBSim write files, open sockets or load another aircraft.

    Examples
    --------
    >>> resolve_aircraft("J3Cub")
    ('J3Cub', None)
    """
    if aircraft in BUNDLED:
        return aircraft, None
    folder = Path(aircraft).expanduser()
    if folder.is_file() and folder.suffix == ".xml":
        folder = folder.parent
    if folder.is_dir():
        xml = folder / f"{folder.name}.xml"
        if not xml.is_file():
            raise ParameterError(f"aircraft folder {str(folder)!r} has no {folder.name}.xml (JSBSim loads FOLDER/FOLDER.xml)")
        root = Path(root_dir())
        scan_aircraft_folder(folder, _engine_dir(folder), root / "systems", _own(root))
        return folder.name, str(folder.resolve().parent)
    root = Path(root_dir())
    bundled_other = root / "aircraft" / aircraft / f"{aircraft}.xml"
    if bundled_other.is_file():  # one of JSBSim's other models: its outputs are nulled once loaded, an <input> is refused
        scan_aircraft_folder(bundled_other.parent, _engine_dir(bundled_other.parent), root / "systems", _own(root), allow_outputs=True)
        return aircraft, None
    raise ParameterError(f"unknown aircraft {aircraft!r}: use one of {', '.join(BUNDLED)} or the path of a folder holding NAME.xml")


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence standard output for the duration: file descriptor 1 and Python's ``sys.stdout``.

    JSBSim prints its banner from C++ on file descriptor 1, and through its Python bindings on
    ``sys.stdout`` when that is not the process's own (a notebook, a doctest, ``redirect_stdout``).
    """
    sys.stdout.flush()
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        try:
            saved = os.dup(1)
        except OSError:  # no file descriptor 1 (embedded interpreters): sys.stdout alone
            yield
            return
        try:
            os.dup2(null.fileno(), 1)
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)


def output_count(fdm: Any) -> int:
    """The outputs (files, sockets) a loaded JSBSim executive has set up: one ``simulation/output[i]/log_rate_hz`` each.

    Parameters
    ----------
    fdm
        A ``jsbsim.FGFDMExec`` with a model loaded.

    Returns
    -------
    int
        How many ``<output>`` directives JSBSim took from the model.
    """
    catalog = fdm.query_property_catalog("simulation/output")
    return sum(1 for line in catalog.splitlines() if line.split(" ")[0].endswith("/log_rate_hz"))


def _silence_outputs(fdm: Any, aircraft: str, user: bool) -> None:
    """Switch JSBSim's outputs off before any is opened (they open at ``run_ic``): refuse a user's, null a bundled one's."""
    n = output_count(fdm)
    if n and user:
        name = fdm.get_output_filename(0)
        raise ParameterError(
            f"aircraft folder {aircraft!r}: JSBSim set up {n} output(s) from it ({name or 'a socket'}) that the check did not find; "
            "remove its <output> elements"
        )
    for i in range(n):
        fdm.set_output_filename(i, os.devnull)
    fdm.disable_output()


def open_fdm(aircraft: str, dt: float = 0.01):  # noqa: ANN201 (jsbsim.FGFDMExec)
    """A JSBSim executive with ``aircraft`` loaded, stepping every ``dt`` seconds, with its console output off.

    Its outputs are disabled (``disable_output``) and a bundled model's output files sent to the null
    device, so a flight writes nothing and connects nowhere.

    Parameters
    ----------
    aircraft
        As :func:`resolve_aircraft`.
    dt
        JSBSim's step, s.

    Returns
    -------
    jsbsim.FGFDMExec
        The executive, before its initial conditions are run.

    Raises
    ------
    ParameterError
        For an unknown aircraft, a folder refused by :func:`resolve_aircraft`, a model JSBSim cannot load,
        or a user's model with an output JSBSim set up.

    Examples
    --------
    >>> fdm = open_fdm("J3Cub", 0.01)
    >>> fdm.get_delta_t(), output_count(fdm)
    (0.01, 0)
    """
    import jsbsim

    name, parent = resolve_aircraft(aircraft)
    with quiet_stdout():
        fdm = jsbsim.FGFDMExec(root_dir())
    fdm.set_debug_level(0)
    if parent is not None:
        fdm.set_aircraft_path(parent)
        engines = os.path.join(parent, name, "Engines")
        if os.path.isdir(engines):
            fdm.set_engine_path(engines)
    try:
        with quiet_stdout():
            loaded = fdm.load_model(name)
    except Exception as exc:  # JSBSim raises its own BaseException subclasses on a broken XML
        raise ParameterError(f"JSBSim could not load aircraft {aircraft!r}: {' '.join(str(exc).split())}") from None
    if not loaded:
        raise ParameterError(f"JSBSim could not load aircraft {aircraft!r}")
    _silence_outputs(fdm, aircraft, user=parent is not None)
    fdm.set_dt(dt)
    return fdm


__all__ = ["BUNDLED", "Airframe", "open_fdm", "resolve_aircraft", "scan_aircraft_folder"]
