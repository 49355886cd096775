"""Fly the generated guidance on a JSBSim 6-DoF airframe, lowest module first.

- :mod:`~acvf_design.sixdof.frames` -- the one place frames and units are converted (toolkit x/y ↔ NED, lat/lon ↔ metres);
- :mod:`~acvf_design.sixdof.aircraft` -- the bundled airframes offered, or a user's aircraft folder;
- :mod:`~acvf_design.sixdof.trim` -- trim in steady wind at the start state;
- :mod:`~acvf_design.sixdof.inner_loop` -- the inner loop (bank, sideslip, altitude, airspeed) and its gains;
- :mod:`~acvf_design.sixdof.scaling` -- paths, starts and gains scaled from 10 m/s to an airframe's speed;
- :mod:`~acvf_design.sixdof.metrics` -- settling to ±2 m / ±5 m, error after settling, bank, excursions;
- :mod:`~acvf_design.sixdof.result` -- :class:`FlightResult` and its figure;
- :mod:`~acvf_design.sixdof.fly` -- :func:`fly`: the 6-DoF run and the kinematic run beside it;
- :mod:`~acvf_design.sixdof.multirotor` -- the paper's Sec. VI experiment with a reduced-order multirotor.
"""
