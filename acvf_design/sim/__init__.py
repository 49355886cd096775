"""Closed-loop simulation of a derived law, lowest module first.

- :mod:`~acvf_design.sim.model` -- the vehicle model: wind triangle (2) and course model (3);
- :mod:`~acvf_design.sim.integrators` -- the one RK4 step;
- :mod:`~acvf_design.sim.metrics` -- settling time, effort, peak acceleration (online, many cases at once);
- :mod:`~acvf_design.sim.results` -- :class:`SimResult` (one run) and :class:`BatchResult` (many);
- :mod:`~acvf_design.sim.loop` -- the numeric closed loop every simulator steps, and the checks of a run;
- :mod:`~acvf_design.sim.closed_loop` -- the same loop as a symbolic program, for the compiled kernels;
- :mod:`~acvf_design.sim.batch`, :mod:`~acvf_design.sim.numba_engine` -- the compiled batched kernels;
- :mod:`~acvf_design.sim.reference` -- the adaptive (solve_ivp) convergence reference;
- :mod:`~acvf_design.sim.simulate` -- :func:`simulate` (one run recorded from the compiled kernel, the scalar loop
  where the kernel cannot fly it) and :func:`simulate_batch`, the entry points;
- :mod:`~acvf_design.sim.plotting` -- the four-panel figure (never switches the matplotlib backend);
- :mod:`~acvf_design.sim.scenarios` -- the paper's scenarios as data.
"""
