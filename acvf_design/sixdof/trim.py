"""Trim an airframe in steady wind at the start of a run: straight and level at the airspeed and course asked for.

JSBSim's initial conditions have two traps here: ``run_ic()`` and the trim overwrite the atmosphere's wind
with the initial-condition wind (a wind set before them vanishes), and ``ic/vt-fps`` / ``ic/beta-deg`` read
back wrong once a wind is set. The recipe that trims cleanly (airspeed exact, no sideslip, no transient):
set the heading and ``ic/vt-fps`` in still air, then ``ic/vw-mag-fps``, then ``ic/vw-dir-deg`` (the direction
the air moves toward, ``atan2(w_E, w_N)``), then the ground velocity ``ic/vn-fps``/``ic/ve-fps`` = air + wind,
then ``run_ic()``, then ``simulation/do_simple_trim = 1``. Every value is read back and checked.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from acvf_design.errors import InfeasibleError
from acvf_design.sim.model import start_heading
from acvf_design.sixdof.jsbsim_frame import course_to_ned, ft_to_m, m_to_ft, xy_to_ne

#: Largest airspeed error (m/s) and sideslip (deg) a trim may leave before it is refused.
TRIM_AIRSPEED_TOL = 0.3
TRIM_BETA_TOL_DEG = 1.0


@dataclass(frozen=True)
class TrimState:
    """What the trim found (controls normalised to [-1, 1], throttle [0, 1]; angles in radians).

    Attributes
    ----------
    throttle, elevator, aileron, rudder
        The trimmed commands (the trim's ``fcs/pitch-trim-cmd-norm`` stays set in the FCS, apart from these).
    theta, alpha
        Pitch attitude and angle of attack.
    heading
        Air-relative heading, toolkit frame (CCW from +x).
    airspeed, beta
        Airspeed (m/s) and sideslip (rad) read back after the trim.
    wind
        ``(w_x, w_y)`` read back from the atmosphere, m/s.
    altitude
        Altitude above sea level, m.

    Examples
    --------
    >>> state = TrimState(0.5, -0.1, 0.0, 0.0, 0.05, 0.05, 0.0, 25.0, 0.0, (0.0, 0.0), 300.0)
    >>> state.to_dict()["throttle"], state.altitude
    (0.5, 300.0)
    """

    throttle: float
    elevator: float
    aileron: float
    rudder: float
    theta: float
    alpha: float
    heading: float
    airspeed: float
    beta: float
    wind: tuple[float, float]
    altitude: float

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        return asdict(self)


def set_initial_conditions(fdm: Any, airspeed: float, wind: tuple[float, float], chi: float, altitude: float) -> float:
    """Write the initial conditions of straight, level flight on course ``chi`` in ``wind`` (the recipe of the module docstring).

    Parameters
    ----------
    fdm
        A ``jsbsim.FGFDMExec`` with its model loaded.
    airspeed
        m/s.
    wind
        ``(w_x, w_y)``, m/s.
    chi
        Course, rad (toolkit frame).
    altitude
        m above sea level.

    Returns
    -------
    float
        The air-relative heading, rad (toolkit frame).
    """
    wx, wy = wind
    psi_a = start_heading(chi, airspeed, wx, wy)  # the faster heading where a wind above the airspeed allows two
    psi_ned = course_to_ned(psi_a)
    w_n, w_e = xy_to_ne(wx, wy)
    fdm["ic/lat-gc-rad"] = 0.0
    fdm["ic/long-gc-rad"] = 0.0
    fdm["ic/h-sl-ft"] = m_to_ft(altitude)
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/phi-rad"] = 0.0
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-rad"] = psi_ned
    fdm["ic/vt-fps"] = m_to_ft(airspeed)  # in still air first (read back wrong once a wind is set)
    fdm["ic/vw-mag-fps"] = m_to_ft(math.hypot(wx, wy))
    fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(w_e, w_n))  # the direction the air moves toward
    fdm["ic/vn-fps"] = m_to_ft(airspeed * math.cos(psi_ned) + w_n)
    fdm["ic/ve-fps"] = m_to_ft(airspeed * math.sin(psi_ned) + w_e)
    fdm["ic/vd-fps"] = 0.0
    return psi_a


def trim(fdm: Any, airspeed: float, wind: tuple[float, float], chi: float, altitude: float) -> TrimState:
    """Initialise and trim ``fdm`` straight and level at ``airspeed`` on course ``chi`` in ``wind``.

    Parameters
    ----------
    fdm
        A ``jsbsim.FGFDMExec`` with its model loaded (:func:`acvf_design.sixdof.aircraft.open_fdm`).
    airspeed
        m/s.
    wind
        ``(w_x, w_y)``, m/s.
    chi
        Course, rad (toolkit frame: counter-clockwise from +x).
    altitude
        m above sea level.

    Returns
    -------
    TrimState
        The trimmed commands and attitude, and the airspeed, sideslip, wind and altitude read back.

    Raises
    ------
    InfeasibleError
        When JSBSim's trim fails, or leaves the airspeed or sideslip off by more than the tolerances.

    Examples
    --------
    >>> import math
    >>> from acvf_design.sixdof.aircraft import open_fdm
    >>> state = trim(open_fdm("J3Cub"), 25.0, (0.0, 0.0), math.pi / 2, 300.0)
    >>> round(state.airspeed, 1), round(state.altitude)
    (25.0, 300)
    """
    import jsbsim

    psi_a = set_initial_conditions(fdm, airspeed, wind, chi, altitude)
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["fcs/throttle-cmd-norm"] = 0.6
    try:
        fdm["simulation/do_simple_trim"] = 1
    except jsbsim.TrimFailureError:
        raise InfeasibleError(f"JSBSim could not trim the aircraft at {airspeed:g} m/s, {altitude:g} m in this wind") from None
    read_v = ft_to_m(fdm["velocities/vtrue-fps"])
    beta = fdm["aero/beta-rad"]
    if abs(read_v - airspeed) > TRIM_AIRSPEED_TOL or abs(math.degrees(beta)) > TRIM_BETA_TOL_DEG:
        raise InfeasibleError(f"trim left airspeed {read_v:.2f} m/s (asked {airspeed:g}) and sideslip {math.degrees(beta):.2f} deg")
    w_x, w_y = ft_to_m(fdm["atmosphere/wind-east-fps"]), ft_to_m(fdm["atmosphere/wind-north-fps"])
    return TrimState(
        throttle=float(fdm["fcs/throttle-cmd-norm"]),
        elevator=float(fdm["fcs/elevator-cmd-norm"]),
        aileron=float(fdm["fcs/aileron-cmd-norm"]),
        rudder=float(fdm["fcs/rudder-cmd-norm"]),
        theta=float(fdm["attitude/theta-rad"]),
        alpha=float(fdm["aero/alpha-rad"]),
        heading=psi_a,
        airspeed=read_v,
        beta=float(beta),
        wind=(w_x, w_y),
        altitude=ft_to_m(fdm["position/h-sl-ft"]),
    )


__all__ = ["TrimState", "trim"]
