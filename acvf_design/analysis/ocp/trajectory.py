"""The optimum replayed with finer RK4 steps as a :class:`~acvf_design.sim.simulate.SimResult`."""

from __future__ import annotations

import numpy as np

from acvf_design.analysis.ocp.problem import OcpProblem
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.sim.metrics import metrics_from_history
from acvf_design.sim.model import bank_command, crab_cosine
from acvf_design.sim.simulate import DEFAULT_DT, HISTORY_KEYS, SimResult

#: Slack on the band when the replayed optimum's settling time is measured (m). The NLP holds
#: |e| <= band at the nodes only; between nodes and within IPOPT's tolerance the replay may exceed it
#: by micrometres (reported as ``max_band_excursion_m``), which would otherwise read "did not settle".
REPLAY_BAND_TOLERANCE = 1e-4


def _history(tr: Transcription, states: np.ndarray, effort: np.ndarray, controls: np.ndarray, substeps: int) -> dict[str, np.ndarray]:
    """Every :data:`HISTORY_KEYS` entry of the replay (law ``"ocp"``: ``chi_d = chi``, ``chi_tilde = 0``, α = 1)."""
    n = states.shape[1]
    e, chi_t = tr.path_values(states)
    v_g = np.asarray(tr.ground_speed.map(n)(states), dtype=float).ravel()
    fine_u = np.repeat(np.asarray(controls, dtype=float), substeps)
    chi_dot = np.r_[fine_u, fine_u[-1:]]
    history = {
        "t": np.linspace(0.0, tr.horizon, n),
        "x": states[0],
        "y": states[1],
        "chi": states[2],
        "v_g": v_g,
        "e": e,
        "chi_t": chi_t,
        "chi_d": states[2].copy(),
        "chi_tilde": np.zeros(n),
        "chi_c": states[2] + chi_dot,
        "chi_dot": chi_dot,
        "a_u": v_g * chi_dot,
        "phi": bank_command(chi_dot, v_g, crab_cosine(states[2], tr.model.airspeed, *tr.model.wind)),
        "effort": effort,
    }
    assert set(history) == set(HISTORY_KEYS)
    return history


def replay(tr: Transcription, problem: OcpProblem, controls: np.ndarray, substeps: int | None = None) -> tuple[SimResult, float]:
    """The optimal control replayed with finer RK4 steps, as a :class:`SimResult`, and the largest |e| after t_s.

    ``substeps`` defaults to the number that gives a step near the simulator's 1 ms. The settling time
    is measured with the band widened by :data:`REPLAY_BAND_TOLERANCE`.
    """
    substeps = substeps or max(1, int(round(tr.h / DEFAULT_DT)))
    states, effort = tr.rollout(problem.start, controls, substeps)
    history = _history(tr, states, effort, controls, substeps)
    t, e = history["t"], history["e"]
    limit = problem.model.bank_limit
    saturated = np.zeros_like(t) if limit is None else (np.abs(history["phi"]) >= limit * (1 - 1e-3)).astype(float)
    metrics = metrics_from_history(
        t, e, history["a_u"], float(effort[-1]), problem.band + REPLAY_BAND_TOLERANCE, phi=history["phi"], saturated=saturated
    )
    after = t >= problem.settle_by - 1e-12
    excursion = float(np.max(np.abs(e[after]))) if np.any(after) else 0.0
    sim = SimResult(
        path=problem.spec.text,
        law="ocp",
        params={"settle_by": float(problem.settle_by), "intervals": float(tr.intervals)},
        model=problem.model,
        start=tuple(float(v) for v in problem.start),
        dt=tr.h / substeps,
        history=history,
        metrics=metrics,
        label=f"minimum effort (settle by {problem.settle_by:g} s)",
    )
    return sim, excursion
