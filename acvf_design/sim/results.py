"""What a simulation returns: :class:`SimResult` (one run, with histories) and :class:`BatchResult` (many, metrics only).

Both the fixed-step and adaptive simulators (:mod:`acvf_design.sim.simulate`, :mod:`acvf_design.sim.reference`)
and the compiled batch kernel (:mod:`acvf_design.sim.batch`) build these, so they live below all three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.fileio import jsonable
from acvf_design.sim.metrics import SETTLING_BAND, Metrics
from acvf_design.sim.model import Model

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec


def band_note(history: dict[str, np.ndarray], band: float) -> str | None:
    """A one-line note where a run never came within the settling band, else ``None``.

    Parameters
    ----------
    history
        The run's history (``e`` is read).
    band
        The settling band half-width, m.

    Returns
    -------
    str or None
        For example ``"never entered the ±0.2 m band (closest |e| = 0.61 m)"``.

    Examples
    --------
    >>> band_note({"e": np.array([3.0, 1.0, 0.6, 0.9])}, 0.2)
    'never entered the ±0.2 m band (closest |e| = 0.6 m)'
    >>> band_note({"e": np.array([3.0, 0.1])}, 0.2) is None
    True
    """
    e = np.abs(np.asarray(history.get("e", ()), dtype=float))
    if e.size == 0 or float(np.min(e)) <= band:
        return None
    return f"never entered the ±{band:g} m band (closest |e| = {float(np.min(e)):.3g} m)"


def _settling_text(m: Metrics) -> str:
    if m.settled and m.settling_time_s is not None:
        return f"settling time {m.settling_time_s:.4g} s"
    return f"did not settle within {m.duration_s:g} s"


@dataclass(repr=False)
class SimResult:
    """One closed-loop run: its configuration, time histories and metrics.

    Attributes
    ----------
    path
        The path's text, as the user wrote it.
    law
        Registered name of the guidance law (``"ocp"`` for a replayed optimal control).
    params
        The law's parameters as flown (defaults filled in), floats.
    model
        Airspeed, wind and acceleration limit of the run.
    start
        ``(x, y, chi)`` at t = 0: metres, metres, radians.
    dt
        Integration step, or the sampling step of an adaptive run (s).
    history
        Arrays keyed by :data:`~acvf_design.sim.loop.HISTORY_KEYS` (and the
        :data:`~acvf_design.sim.loop.FLAG_KEYS` the law returns), one sample per step including t = 0.
    metrics
        The run's :class:`~acvf_design.sim.metrics.Metrics`.
    label
        Legend label (default: the law's name).
    spec
        The parsed path the run flew (``None`` where only the text is known); plotting draws it
        without parsing the text again. It is not pickled (a used spec holds generated functions):
        a result sent between processes arrives with ``spec = None`` and plotting parses ``path``.
    engine
        What flew the run: ``"compiled"`` (the batched C kernel, with the history recorded from it),
        ``"scalar: <why>"`` (the Python loop, and why the kernel did not fly it), ``"reference (<method>)"``
        (the adaptive :func:`~acvf_design.sim.reference.simulate_reference`); empty for a run built
        elsewhere (an optimal control replayed).
    band
        Half-width of the settling band the metrics used, m.

    Examples
    --------
    >>> import math
    >>> from acvf_design.sim.simulate import simulate
    >>> run = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=0.5, engine="scalar")
    >>> run.history["t"].size, run.dt
    (501, 0.001)
    >>> run.engine
    "scalar: asked for (engine='scalar')"
    >>> print(repr(run).splitlines()[0])
    SimResult(law='proposed', path='10*sin(0.05*x)', 501 samples over 0.5 s, dt = 0.001 s, engine scalar: asked for (engine='scalar'))
    """

    path: str
    law: str
    params: dict[str, float]
    model: Model
    start: tuple[float, float, float]
    dt: float
    history: dict[str, np.ndarray]
    metrics: Metrics
    label: str = ""
    spec: PathSpec | None = field(default=None, compare=False)
    engine: str = field(default="", compare=False)
    band: float = SETTLING_BAND

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["spec"] = None
        return state

    def __repr__(self) -> str:
        m = self.metrics
        samples = len(self.history.get("t", ()))
        engine = f", engine {self.engine}" if self.engine else ""
        return (
            f"SimResult(law={self.law!r}, path={self.path!r}, {samples} samples over {m.duration_s:g} s, dt = {self.dt:g} s{engine})\n"
            f"  {_settling_text(m)} (|e| <= {self.band:g} m), effort {m.control_effort:.4g} m²/s³, "
            f"peak |a_u| {m.peak_accel:.4g} m/s²"
        )

    def to_dict(self, include_history: bool = False) -> dict[str, Any]:
        """Strict-JSON summary: configuration and metrics (the histories only when asked).

        Parameters
        ----------
        include_history
            Also put every recorded array of :attr:`history` under ``"history"`` (as lists); by
            default the summary holds the configuration and the metrics alone.

        Returns
        -------
        dict
            ``path``, ``law``, ``label`` (the law's name when empty), ``params``, ``airspeed`` (m/s),
            ``wind`` (``speed`` m/s, ``direction_deg``, components ``w_x``, ``w_y`` m/s), ``a_max`` (m/s²),
            ``bank_limit_deg``, ``roll_tau_s``, ``roll_rate_limit_deg_s``, ``roll_delay_s``, ``band_m``, ``start`` (``x``, ``y`` m, ``chi_deg``), ``dt`` (s), then the
            keys of :meth:`~acvf_design.sim.metrics.Metrics.to_dict`; NumPy values become
            Python ones and non-finite floats ``None`` (:func:`~acvf_design.fileio.jsonable`).

        Examples
        --------
        >>> import json, math
        >>> from acvf_design.sim.simulate import simulate
        >>> run = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=0.1, engine="scalar")
        >>> summary = run.to_dict()
        >>> summary["law"], summary["start"], "history" in summary
        ('proposed', {'x': -100.0, 'y': -20.0, 'chi_deg': 90.0}, False)
        >>> full = run.to_dict(include_history=True)
        >>> len(full["history"]["t"]) == run.history["t"].size
        True
        >>> _ = json.dumps(full, allow_nan=False)  # strict JSON
        """
        wx, wy = self.model.wind
        out: dict[str, Any] = {
            "path": self.path,
            "law": self.law,
            "label": self.label or self.law,
            "params": self.params,
            "airspeed": self.model.airspeed,
            "wind": {
                "speed": self.model.wind_speed,
                "direction_deg": round(math.degrees(self.model.wind_direction), 9),
                "w_x": wx,
                "w_y": wy,
            },
            "a_max": self.model.a_max,
            "bank_limit_deg": None if self.model.bank_limit is None else math.degrees(self.model.bank_limit),
            "roll_tau_s": self.model.roll_tau,
            "roll_rate_limit_deg_s": None if self.model.roll_rate_limit is None else math.degrees(self.model.roll_rate_limit),
            "roll_delay_s": self.model.roll_delay,
            "band_m": self.band,
            "start": {"x": self.start[0], "y": self.start[1], "chi_deg": round(math.degrees(self.start[2]), 9)},
            "dt": self.dt,
            **self.metrics.to_dict(),
        }
        if include_history:
            out["history"] = dict(self.history)
        return jsonable(out)

    def plot(self, ax: Any = None, label: str | None = None, zoom: tuple[float, float] | None = (-0.5, 0.5)) -> Any:
        """Draw the four panels of the paper's Figs. 3-5 and return the figure (the backend is left as it is).

        Panels: (a) trajectory over the path, (b) course, (c) tracking error with a zoomed inset,
        (d) lateral acceleration. Pass the four axes of an earlier call (``fig.axes[:4]``) as ``ax``
        to overlay runs.

        Parameters
        ----------
        ax
            The four matplotlib axes to draw into (a 2x2 array or a sequence of four, in panel order);
            ``None`` opens a new 2x2 figure with :mod:`matplotlib.pyplot`.
        label
            Legend label of the run; ``None`` (or empty): :attr:`label`, else the law's name.
        zoom
            ``(low, high)`` limits (m) of the inset on the tracking error, which shows t from 0.2 t_end
            to t_end with the settling band ±0.2 m dashed; ``None`` draws no inset.

        Returns
        -------
        matplotlib.figure.Figure
            The figure the panels belong to.

        Examples
        --------
        >>> import math
        >>> from matplotlib.figure import Figure
        >>> from acvf_design.sim.simulate import simulate
        >>> run = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=0.1, engine="scalar")
        >>> fig = Figure()
        >>> run.plot(ax=fig.subplots(2, 2), label="proposed, 0.1 s") is fig
        True
        >>> [ax.get_title() for ax in fig.axes]
        ['(a) trajectory', '(b) course angle', '(c) tracking error', '(d) lateral acceleration']
        """
        from acvf_design.sim.plotting import plot_runs

        return plot_runs([self], axes=ax, labels=[label or self.label or self.law], zoom=zoom)


@dataclass(repr=False)
class BatchResult:
    """Many closed-loop runs of one law on one path: metrics per case and the final states (no histories).

    Attributes
    ----------
    path
        The path's text.
    law
        Registered name of the guidance law.
    metrics
        One :class:`~acvf_design.sim.metrics.Metrics` per case, ``None`` for a case that failed.
    final_state
        ``(n, 3)`` array of ``(x, y, chi)`` at the end (m, m, rad); a failed case keeps its last
        defined state.
    failures
        Per case, why it stopped (it left the path's domain or a value was not finite), else ``None``.

    Examples
    --------
    >>> from acvf_design.sim.simulate import simulate_batch
    >>> batch = simulate_batch("sqrt(60 - x)", "proposed", [(50.0, 0.0, 0.0), (-100.0, 5.0, 0.0)], duration=3.0, backend="numpy")
    >>> batch.metrics[0] is None, batch.failures[0].startswith("undefined or not finite"), batch.failures[1]
    (True, True, None)
    """

    path: str
    law: str
    metrics: list[Metrics | None]
    final_state: np.ndarray
    failures: list[str | None]

    @property
    def settled_fraction(self) -> float:
        """Fraction of cases that settled within the horizon (failed cases count as not settled)."""
        return float(np.mean([m is not None and m.settled for m in self.metrics]))

    def settling_times(self) -> np.ndarray:
        """Settling times (s) of the cases that settled, in case order."""
        return np.array([m.settling_time_s for m in self.metrics if m is not None and m.settled], dtype=float)

    def __repr__(self) -> str:
        n = len(self.metrics)
        failed = sum(f is not None for f in self.failures)
        times = self.settling_times()
        spread = f", settling {np.min(times):.2f}-{np.max(times):.2f} s" if times.size else ""
        return f"BatchResult(law={self.law!r}, path={self.path!r}, {n} cases: {self.settled_fraction:.1%} settled{spread}, {failed} failed)"

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON form: per-case metrics (``None`` for failures), final states and failure messages."""
        return jsonable(
            {
                "path": self.path,
                "law": self.law,
                "cases": len(self.metrics),
                "settled_fraction": self.settled_fraction,
                "metrics": [m.to_dict() if m is not None else None for m in self.metrics],
                "final_state": self.final_state,
                "failures": self.failures,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Histogram of the settling times of the cases that settled; returns the axes (the backend is left as it is).

        The title names the law, the path and how many cases did not settle (failed ones included);
        the histogram has ``min(50, max(5, int(sqrt(n))))`` bins for ``n`` settled cases.

        Parameters
        ----------
        ax
            A matplotlib axes to draw into; ``None`` opens a new figure with :mod:`matplotlib.pyplot`.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn into.

        Examples
        --------
        >>> from matplotlib.figure import Figure
        >>> from acvf_design.sim.simulate import simulate_batch
        >>> batch = simulate_batch("0", "proposed", [(0.0, 0.5, 0.0), (0.0, -1.0, 0.0), (0.0, 2.0, 0.0)], duration=3.0, dt=0.01, backend="numpy")
        >>> ax = Figure().subplots()
        >>> batch.plot(ax=ax) is ax
        True
        >>> ax.get_title(), ax.get_xlabel()
        ('proposed on 0: 1 of 3 not settled', 'settling time (s)')
        """
        if ax is None:
            from acvf_design.sim.plotting import pyplot

            _, ax = pyplot().subplots(figsize=(6, 4))
        times = self.settling_times()
        if times.size:
            ax.hist(times, bins=min(50, max(5, int(math.sqrt(times.size)))))
        unsettled = len(self.metrics) - times.size
        ax.set(
            xlabel="settling time (s)", ylabel="cases", title=f"{self.law} on {self.path}: {unsettled} of {len(self.metrics)} not settled"
        )
        ax.grid(True, alpha=0.3)
        return ax


__all__ = ["BatchResult", "SimResult", "band_note"]
