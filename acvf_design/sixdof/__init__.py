"""Fly the generated guidance on a JSBSim 6-DoF airframe, lowest module first.

- :mod:`~acvf_design.sixdof.jsbsim_frame` -- frames and units (toolkit x/y ↔ NED, lat/lon ↔ metres);
- :mod:`~acvf_design.sixdof.aircraft` -- the bundled airframes offered, or a user's aircraft folder checked
  before JSBSim loads it;
- :mod:`~acvf_design.sixdof.trim` -- trim in steady wind at the start state;
- :mod:`~acvf_design.sixdof.inner_loop` -- the inner loop (bank, sideslip, altitude, airspeed) and its gains;
- :mod:`~acvf_design.sixdof.scaling` -- paths, starts and gains scaled from 10 m/s to an airframe's speed;
- :mod:`~acvf_design.sixdof.outcome` -- the metrics of a run (settling to ±2 m / ±5 m, error after settling,
  bank, excursions), what it did in one line (settled, slow, limit cycle, ...) and :class:`FlightResult` with its figure;
- :mod:`~acvf_design.sixdof.identification` -- :func:`identify`: the roll model (τ, rate limit, delay) fitted to bank
  steps and doublets flown on the airframe (cached), :class:`RollIdentification` and :func:`load_identification`;
- :mod:`~acvf_design.sixdof.guided_flight` -- :func:`fly`: the 6-DoF run with the kinematic and the identified
  model's runs beside it;
- :mod:`~acvf_design.sixdof.multirotor` -- the paper's Sec. VI experiment with a reduced-order multirotor.
"""

from acvf_design.sixdof.guided_flight import FlightSetup, fly
from acvf_design.sixdof.identification import RollIdentification, identify, load_identification
from acvf_design.sixdof.outcome import FlightResult

__all__ = ["FlightResult", "FlightSetup", "RollIdentification", "fly", "identify", "load_identification"]
