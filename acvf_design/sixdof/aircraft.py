"""The airframes offered: JSBSim's bundled models that fly a guided path well, or a user's own aircraft folder.

JSBSim ships about sixty models and no small UAV; of the light aircraft, ``J3Cub`` (22–30 m/s), ``c172p``
and ``c172x`` (35–55 m/s) trim and fly with the default inner loop of
:mod:`acvf_design.sixdof.inner_loop`. A real UAV is an aircraft XML the user supplies: pass the folder
that holds ``NAME.xml`` (its engines in the folder's ``Engines/`` or the bundled ``engine/``).

A user's folder is read before JSBSim loads it and refused when it would make JSBSim write files, open
sockets or load another aircraft (:mod:`acvf_design.sixdof.guard`). Whatever the model, JSBSim's outputs
are switched off once it is loaded: a bundled model's own output files (``c172x`` logs a CSV into JSBSim's
data folder) go to the null device, and a user's model that still declares one is refused before any
output is opened.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.sixdof.guard import scan_aircraft_folder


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

    A folder is read first (:func:`acvf_design.sixdof.guard.scan_aircraft_folder`), with its engines where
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
    """Send file descriptor 1 to the null device for the duration (JSBSim prints its banner from C++ on stdout)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no file descriptor 1 (embedded interpreters): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as null:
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


__all__ = ["BUNDLED", "Airframe", "open_fdm", "output_count", "quiet_stdout", "resolve_aircraft", "root_dir"]
