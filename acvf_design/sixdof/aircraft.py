"""The airframes offered: JSBSim's bundled models that fly a guided path well, or a user's own aircraft folder.

JSBSim ships about sixty models and no small UAV; of the light aircraft, ``J3Cub`` (22–30 m/s), ``c172p``
and ``c172x`` (35–55 m/s) trim and fly with the default inner loop of
:mod:`acvf_design.sixdof.inner_loop`. A real UAV is an aircraft XML the user supplies: pass the folder
that holds ``NAME.xml`` (its engines in the folder's ``Engines/`` or the bundled ``engine/``).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from acvf_design.errors import ParameterError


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


def resolve_aircraft(aircraft: str) -> tuple[str, str | None]:
    """``(model name, aircraft folder's parent or None)`` for a bundled name or a user's aircraft folder.

    Raises
    ------
    ParameterError
        For a name that is neither a bundled model nor a folder holding ``NAME.xml``.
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
        return folder.name, str(folder.resolve().parent)
    bundled_other = Path(root_dir()) / "aircraft" / aircraft / f"{aircraft}.xml"
    if bundled_other.is_file():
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


def open_fdm(aircraft: str, dt: float = 0.01):  # noqa: ANN201 (jsbsim.FGFDMExec)
    """A JSBSim executive with ``aircraft`` loaded, stepping every ``dt`` seconds, with its console output off.

    Raises
    ------
    ParameterError
        For an unknown aircraft or a model JSBSim cannot load.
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
    fdm.set_dt(dt)
    return fdm


__all__ = ["BUNDLED", "Airframe", "open_fdm", "quiet_stdout", "resolve_aircraft", "root_dir"]
