"""Fly the generated guidance on a JSBSim 6-DoF airframe, lowest module first.

- :mod:`~acvf_design.sixdof.jsbsim_frame` -- frames and units (toolkit x/y ↔ NED, lat/lon ↔ metres);
- :mod:`~acvf_design.sixdof.aircraft` -- the bundled airframes offered, or a user's aircraft folder checked
  before JSBSim loads it;
- :mod:`~acvf_design.sixdof.trim` -- trim in steady wind at the start state;
- :mod:`~acvf_design.sixdof.inner_loop` -- the inner loop (bank, sideslip, altitude, airspeed) and its gains;
- :mod:`~acvf_design.sixdof.scaling` -- paths, starts and gains scaled from 10 m/s to an airframe's speed;
- :mod:`~acvf_design.sixdof.outcome` -- the metrics of a run (settling to ±2 m / ±5 m, error after settling,
  bank, excursions) and :class:`FlightResult` with its figure;
- :mod:`~acvf_design.sixdof.guided_flight` -- :func:`fly`: the 6-DoF run and the kinematic run beside it;
- :mod:`~acvf_design.sixdof.multirotor` -- the paper's Sec. VI experiment with a reduced-order multirotor.
"""

from acvf_design.sixdof.guided_flight import FlightSetup, fly
from acvf_design.sixdof.outcome import FlightResult

__all__ = ["FlightResult", "FlightSetup", "fly"]
