"""The one classical RK4 step, shared by the scalar simulator, the batched NumPy path and the OCP.

The step is plain arithmetic, so the same function integrates Python floats (a tuple state),
NumPy arrays (one row per case) and CasADi symbols (the OCP's transcription). The compiled C and
numba kernels print the same stages in their templates and are tested equal to it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

State = TypeVar("State")


def _shift(state: Any, h: float, k: Any) -> Any:
    return state + h * k


def _combine(state: Any, dt: float, k1: Any, k2: Any, k3: Any, k4: Any) -> Any:
    w = dt / 6.0
    if type(state) is tuple:
        return tuple([s + w * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)])  # noqa: B905
    return state + w * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_step(
    rhs: Callable[[Any], tuple[Any, Any]], state: State, dt: float, first: tuple[Any, Any] | None = None
) -> tuple[State, Any, tuple[Any, Any, Any, Any]]:
    """One RK4 step of ``ds/dt = rhs(s)``.

    Parameters
    ----------
    rhs
        ``rhs(state) -> (derivative, extra)``; ``extra`` (the law's outputs at the stage) is kept
        for the first stage only.
    state
        A tuple of floats, a NumPy array or a CasADi expression. A tuple state may be longer than
        the derivative (trailing entries are carried unchanged only if the derivative covers them).
    dt
        Step length (s).
    first
        ``rhs(state)`` when the caller has it already (the first stage is then not evaluated again).

    Returns
    -------
    tuple
        ``(new_state, extra_at_start, (k1, k2, k3, k4))``.

    Examples
    --------
    >>> new, extra, _ = rk4_step(lambda s: ((s[0],), "start"), (1.0,), 0.1)  # ds/dt = s
    >>> round(new[0], 8), extra  # e**0.1 = 1.10517092 to the step's fourth order
    (1.10517083, 'start')
    """
    if isinstance(state, list):
        state = tuple(state)  # type: ignore[assignment]
    k1, extra = rhs(state) if first is None else first
    if type(state) is tuple:  # the scalar simulator's hot path, written out (same arithmetic as below)
        h = dt / 2
        k2, _ = rhs(tuple([s + h * d for s, d in zip(state, k1)]))  # noqa: B905
        k3, _ = rhs(tuple([s + h * d for s, d in zip(state, k2)]))  # noqa: B905
        k4, _ = rhs(tuple([s + dt * d for s, d in zip(state, k3)]))  # noqa: B905
        return _combine(state, dt, k1, k2, k3, k4), extra, (k1, k2, k3, k4)  # type: ignore[return-value]
    k2, _ = rhs(_shift(state, dt / 2, k1))
    k3, _ = rhs(_shift(state, dt / 2, k2))
    k4, _ = rhs(_shift(state, dt, k3))
    return _combine(state, dt, k1, k2, k3, k4), extra, (k1, k2, k3, k4)


__all__ = ["rk4_step"]
