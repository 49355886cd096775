"""Held-course warm starts: straight flight from the start for a while, then a law's closed loop from there.

A law's run turns onto the path at once, so every law start begins near the optima that join the path as
early as the laws do. When the settle-by time leaves room, a much cheaper optimum can join the path later
and further along, cutting across what the laws follow (here, the valley of a cubic):
on ``y = 0.0005x³ - 0.05x² + 0.5x`` from (0, 50) heading east, settled by 20 s of 30 s under a 45° bank
limit, every law's run and 7 of their 9 perturbed copies stop at 218.1 m²/s³, while each law flown after a
held course of 5 s leads to 34.62. A held-course start holds the initial course for
:data:`HOLD_FRACTION` of the settle-by time (whole shooting intervals), then flies the law, with the
parameters its run was flown with, from where the straight flight left it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from acvf_design.analysis.ocp.guesses import LawRun, fly_law, guess_from_history, straight_guess
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.sim.model import ground_speed, kinematics

if TYPE_CHECKING:
    from acvf_design.analysis.ocp.problem import OcpProblem

#: Fraction of the settle-by time a held-course start flies straight before the law takes over.
HOLD_FRACTION = 0.25


def hold_intervals(tr: Transcription, settle_by: float, fraction: float | None = HOLD_FRACTION) -> int:
    """Shooting intervals flown straight: ``fraction`` of ``settle_by``, rounded, at most ``N - 1`` (0: no held start)."""
    if fraction is None or fraction <= 0 or settle_by <= 0:
        return 0
    return int(min(round(fraction * settle_by / tr.h), tr.intervals - 1))


def held_guess(tr: Transcription, problem: OcpProblem, run: LawRun, intervals: int) -> np.ndarray:
    """The decision vector of ``run``'s law flown after ``intervals`` intervals of straight flight.

    The straight part is flown at the start's course and ground speed (what the shooting model's RK4
    steps give for a zero course rate); the law flies the rest of the horizon from its end, at the run's
    step and parameters. Where the law fails from there, the guess is straight flight
    over the whole horizon (the start is still solved: it is planned under its label).
    """
    if run.sim is None or intervals < 1:
        return straight_guess(tr, problem.start)
    x0, y0, chi0 = (float(v) for v in problem.start)
    wind_x, wind_y = problem.model.wind
    x_dot, y_dot = kinematics(chi0, ground_speed(chi0, problem.model.airspeed, wind_x, wind_y), np)
    t = tr.times[: intervals + 1]
    straight = np.vstack([x0 + x_dot * t, y0 + y_dot * t, np.full_like(t, chi0)])
    t_hold = intervals * tr.h
    state = (float(straight[0, intervals]), float(straight[1, intervals]), chi0)
    sim = run.sim
    dt = float(sim.dt)
    duration = math.ceil((tr.horizon - t_hold) / dt - 1e-6) * dt  # whole steps, to the horizon or just past it
    flown = fly_law(problem.spec, run.law, state, problem.model, dict(sim.params), duration, dt)
    if flown.sim is None:
        return straight_guess(tr, problem.start)
    history = flown.sim.history
    joined = {key: np.r_[straight[i, :intervals], np.asarray(history[key], dtype=float)] for i, key in enumerate(("x", "y", "chi"))}
    joined["t"] = np.r_[tr.times[:intervals], t_hold + np.asarray(history["t"], dtype=float)]
    return guess_from_history(tr, joined)
