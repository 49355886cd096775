"""Frames and units between the toolkit (x/y, angles CCW from +x) and JSBSim (north-east-down, feet).

The map between the two frames is :mod:`acvf_design.frames` (+x is east, +y is north, an angle χ is the
NED angle ``π/2 − χ``, a left turn is a negative NED roll); here it is applied to JSBSim's quantities:

- positions and velocities: :func:`xy_to_ne`, :func:`ne_to_xy`;
- courses and headings: :func:`course_to_ned` (in [0, 2π)) and :func:`course_from_ned` (in (−π, π]);
- a bank φ is the NED roll (right wing down positive), so the toolkit's signed bank is ``−roll``;
- feet and knots to SI;
- latitude/longitude become local metres on a sphere of radius R + h (Earth radius plus altitude):
  leaving the altitude out costs about 0.15 ppm per metre of altitude, as large as the tracking error
  measured at a few km from the origin.

Nothing else in :mod:`acvf_design.sixdof` converts a frame or a unit.
"""

from __future__ import annotations

import math
from typing import Any

from acvf_design.frames import ne_to_xy, ned_angle, ned_turn, xy_to_ne

#: Metres per foot.
FT = 0.3048
#: Knots to m/s.
KT = 1852.0 / 3600.0


def ft_to_m(value: float) -> float:
    """Feet (or ft/s) to metres (or m/s).

    Parameters
    ----------
    value
        A length in feet (or a speed in ft/s).

    Returns
    -------
    float
        The same in metres (or m/s).

    Examples
    --------
    >>> ft_to_m(1000.0)
    304.8
    """
    return value * FT


def m_to_ft(value: float) -> float:
    """Metres (or m/s) to feet (or ft/s).

    Parameters
    ----------
    value
        A length in metres (or a speed in m/s).

    Returns
    -------
    float
        The same in feet (or ft/s).

    Examples
    --------
    >>> m_to_ft(0.3048), round(m_to_ft(100.0), 6)
    (1.0, 328.08399)
    """
    return value / FT


def wrap(angle: float) -> float:
    """``angle`` wrapped to (−π, π].

    Parameters
    ----------
    angle
        An angle, rad.

    Returns
    -------
    float
        The same direction as an angle in (−π, π], rad.

    Examples
    --------
    >>> import math
    >>> round(math.degrees(wrap(math.radians(270.0))), 9), wrap(math.pi) == math.pi
    (-90.0, True)
    """
    return math.atan2(math.sin(angle), math.cos(angle))


def course_to_ned(chi: float) -> float:
    """Toolkit angle χ (rad, CCW from +x = east) → NED angle (rad, clockwise from north), in [0, 2π).

    Parameters
    ----------
    chi
        A course or heading in the toolkit's frame, rad (counter-clockwise from +x = east).

    Returns
    -------
    float
        The NED angle, rad (clockwise from north), in [0, 2π).

    Examples
    --------
    >>> import math
    >>> course_to_ned(math.pi / 2), course_to_ned(0.0) == math.pi / 2  # north, east
    (0.0, True)
    >>> math.degrees(course_to_ned(math.pi))  # west
    270.0
    """
    return ned_angle(chi) % (2 * math.pi)


def course_from_ned(psi: float) -> float:
    """NED angle (rad, clockwise from north) → toolkit angle (rad, CCW from +x = east), in (−π, π].

    Parameters
    ----------
    psi
        A course or heading in NED, rad (clockwise from north).

    Returns
    -------
    float
        The toolkit angle, rad (counter-clockwise from +x = east), wrapped by :func:`wrap`.

    Examples
    --------
    >>> import math
    >>> course_from_ned(0.0) == math.pi / 2, course_from_ned(math.pi / 2)  # north, east
    (True, 0.0)
    >>> course_from_ned(math.pi) == -math.pi / 2  # south
    True
    """
    return wrap(ned_angle(psi))


def bank_from_roll(roll: float) -> float:
    """NED roll φ (right wing down positive) → the toolkit's signed bank (positive turns left, CCW).

    Parameters
    ----------
    roll
        JSBSim's roll angle, rad (right wing down positive).

    Returns
    -------
    float
        The toolkit's signed bank, rad (``-roll``).

    Examples
    --------
    >>> bank_from_roll(0.3)  # right wing down: a right (clockwise) turn
    -0.3
    """
    return ned_turn(roll)


def roll_from_bank(bank: float) -> float:
    """The toolkit's signed bank (positive turns left) → NED roll (right wing down positive).

    Parameters
    ----------
    bank
        The toolkit's signed bank, rad (positive turns left, counter-clockwise).

    Returns
    -------
    float
        JSBSim's roll angle, rad (``-bank``).

    Examples
    --------
    >>> roll_from_bank(0.3), roll_from_bank(bank_from_roll(0.2))
    (-0.3, 0.2)
    """
    return ned_turn(bank)


def latlon_to_local(lat: float, lon: float, lat0: float, lon0: float, radius: float) -> tuple[float, float]:
    """Geocentric latitude/longitude (rad) → toolkit ``(x, y)`` in metres about the origin ``(lat0, lon0)``.

    ``radius`` is the distance from the Earth's centre to the vehicle (Earth radius **plus altitude**), m.
    The map is the local tangent plane's: north = (lat − lat0)·r, east = (lon − lon0)·r·cos(lat0).

    Parameters
    ----------
    lat, lon
        The vehicle's geocentric latitude and longitude, rad.
    lat0, lon0
        The origin's, rad.
    radius
        Distance from the Earth's centre to the vehicle, m.

    Returns
    -------
    tuple of float
        ``(x, y)``: metres east and north of the origin.

    Examples
    --------
    >>> radius = 6_371_000.0 + 300.0
    >>> x, y = latlon_to_local(100.0 / radius, 50.0 / radius, 0.0, 0.0, radius)
    >>> round(x, 9), round(y, 9)
    (50.0, 100.0)
    """
    north = (lat - lat0) * radius
    east = wrap(lon - lon0) * radius * math.cos(lat0)
    return ne_to_xy(north, east)


def local_to_latlon(x: float, y: float, lat0: float, lon0: float, radius: float) -> tuple[float, float]:
    """Toolkit ``(x, y)`` in metres about ``(lat0, lon0)`` → geocentric latitude/longitude (rad); inverse of :func:`latlon_to_local`.

    Parameters
    ----------
    x, y
        Metres east and north of the origin.
    lat0, lon0
        The origin's geocentric latitude and longitude, rad.
    radius
        Distance from the Earth's centre to the vehicle, m.

    Returns
    -------
    tuple of float
        ``(lat, lon)``, rad.

    Examples
    --------
    >>> radius = 6_371_000.0 + 300.0
    >>> lat, lon = local_to_latlon(50.0, 100.0, 0.5, 0.1, radius)
    >>> x, y = latlon_to_local(lat, lon, 0.5, 0.1, radius)
    >>> round(x, 6), round(y, 6)
    (50.0, 100.0)
    """
    north, east = xy_to_ne(x, y)
    return lat0 + north / radius, lon0 + east / (radius * math.cos(lat0))


def read_state(fdm: Any, origin: tuple[float, float, float, float]) -> dict[str, float]:
    """The measured state of a JSBSim executive in the toolkit's frame and SI units (the flights' only reader of JSBSim).

    Parameters
    ----------
    fdm
        A ``jsbsim.FGFDMExec`` whose initial conditions have been run.
    origin
        ``(lat0, lon0, x0, y0)``: the latitude and longitude (rad) that are the toolkit position ``(x0, y0)`` (m).

    Returns
    -------
    dict of str to float
        ``x, y`` (m), ``chi`` (course, rad), ``v_g`` (m/s); ``phi, theta`` (NED roll and pitch, rad), ``p, q, r``
        (rad/s), ``beta`` (rad), ``h`` (m above sea level), ``h_dot`` (m/s up) and ``airspeed`` (m/s).

    Examples
    --------
    >>> from acvf_design.sixdof.aircraft import open_fdm
    >>> from acvf_design.sixdof.trim import trim
    >>> fdm = open_fdm("J3Cub", 0.01)
    >>> _ = trim(fdm, 25.0, (0.0, 0.0), 0.0, 300.0)
    >>> s = read_state(fdm, (fdm["position/lat-gc-rad"], fdm["position/long-gc-rad"], 10.0, 5.0))
    >>> round(s["x"], 6), round(s["y"], 6), round(s["airspeed"], 1), round(s["h"])
    (10.0, 5.0, 25.0, 300)
    """
    lat0, lon0, x0, y0 = origin
    radius = fdm["position/radius-to-vehicle-ft"] * FT  # Earth radius + altitude
    dx, dy = latlon_to_local(fdm["position/lat-gc-rad"], fdm["position/long-gc-rad"], lat0, lon0, radius)
    vx, vy = ne_to_xy(fdm["velocities/v-north-fps"] * FT, fdm["velocities/v-east-fps"] * FT)
    return {
        "x": x0 + dx,
        "y": y0 + dy,
        "chi": math.atan2(vy, vx),
        "v_g": math.hypot(vx, vy),
        "phi": fdm["attitude/phi-rad"],
        "theta": fdm["attitude/theta-rad"],
        "p": fdm["velocities/p-rad_sec"],
        "q": fdm["velocities/q-rad_sec"],
        "r": fdm["velocities/r-rad_sec"],
        "beta": fdm["aero/beta-rad"],
        "h": fdm["position/h-sl-ft"] * FT,
        "h_dot": -fdm["velocities/v-down-fps"] * FT,
        "airspeed": fdm["velocities/vtrue-fps"] * FT,
    }


def fly_commands(fdm: Any, commands: dict[str, float], substeps: int) -> None:
    """Set the inner loop's normalised commands on the JSBSim ``fdm`` and run it ``substeps`` steps.

    Parameters
    ----------
    fdm
        A ``jsbsim.FGFDMExec``.
    commands
        ``aileron``, ``elevator``, ``rudder`` and ``throttle`` (JSBSim's normalised commands), as
        :meth:`~acvf_design.sixdof.inner_loop.InnerLoop.command` gives them.
    substeps
        JSBSim steps to run with them held (one guidance step).

    Examples
    --------
    >>> class Recorder(dict):
    ...     runs = 0
    ...     def run(self):
    ...         Recorder.runs += 1
    >>> fdm = Recorder()
    >>> fly_commands(fdm, {"aileron": 0.1, "elevator": -0.2, "rudder": 0.0, "throttle": 0.6}, 2)
    >>> fdm["fcs/aileron-cmd-norm"], Recorder.runs
    (0.1, 2)
    """
    fdm["fcs/aileron-cmd-norm"] = commands["aileron"]
    fdm["fcs/elevator-cmd-norm"] = commands["elevator"]
    fdm["fcs/rudder-cmd-norm"] = commands["rudder"]
    fdm["fcs/throttle-cmd-norm"] = commands["throttle"]
    for _ in range(substeps):
        fdm.run()


__all__ = [
    "FT",
    "KT",
    "bank_from_roll",
    "course_from_ned",
    "course_to_ned",
    "fly_commands",
    "ft_to_m",
    "latlon_to_local",
    "local_to_latlon",
    "m_to_ft",
    "ne_to_xy",
    "read_state",
    "roll_from_bank",
    "wrap",
    "xy_to_ne",
]
