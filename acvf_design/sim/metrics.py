"""Performance metrics of a closed-loop run: settling time, control effort, peak acceleration, overshoot, RMS.

The :class:`MetricTracker` is updated sample by sample for many cases at once, so batched runs need
no stored histories. Settling time is the first time after which |e| stays within the band
(0.2 m, the paper's §V); the crossing is interpolated linearly between samples. A run whose last
sample is outside the band did not settle: that is ``settled = False`` and ``settling_time_s = None``,
never a number.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: Half-width of the settling band, metres (paper §V).
SETTLING_BAND = 0.2


@dataclass(frozen=True)
class Metrics:
    """Metrics of one run (units: s, m²/s³, m/s², m).

    ``peak_bank_deg`` is the largest |φ| flown (degrees; the bank of a coordinated turn at the recorded
    course rate, or the roll-lag state), ``bank_saturation_fraction`` the fraction of samples at which the
    commanded bank was at or beyond the bank limit (0 without a limit). Both are ``None`` where a
    backend did not track the bank.

    Attributes
    ----------
    settled
        Whether |e| ended inside the settling band (:data:`SETTLING_BAND`) and stayed there.
    settling_time_s
        Time from the start after which |e| stays within the band, s; ``None`` when not settled.
    control_effort
        The integrated control effort ∫a_u² dt, m²/s³.
    peak_accel
        The largest |a_u|, m/s².
    overshoot_m
        The largest error of the sign opposite to the initial error, m (0 if it never crosses).
    rms_error_after_settling_m
        RMS of e over the samples after settling, m; ``None`` when not settled.
    final_error_m
        The error at the last sample, m.
    duration_s
        Length of the run, s.
    peak_bank_deg
        The largest |φ| flown, degrees; ``None`` where not tracked.
    bank_saturation_fraction
        Fraction of the samples at which the bank command was clipped; ``None`` where not tracked.

    Examples
    --------
    >>> m = Metrics(True, 1.5, 3.0, 2.0, 0.0, 0.1, 0.1, 2.0)
    >>> m.to_dict()["settling_time_s"], m.peak_bank_deg
    (1.5, None)
    """

    settled: bool
    settling_time_s: float | None
    control_effort: float
    peak_accel: float
    overshoot_m: float
    rms_error_after_settling_m: float | None
    final_error_m: float
    duration_s: float
    peak_bank_deg: float | None = None
    bank_saturation_fraction: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (``None`` where a value does not exist)."""
        return asdict(self)


class MetricTracker:
    """Accumulates the metrics of ``n`` cases from samples ``(t, e, a_u)``, one step or a block at a time.

    Parameters
    ----------
    n
        Number of cases.
    band
        Settling band half-width in metres.

    Examples
    --------
    >>> tracker = MetricTracker(2)
    >>> tracker.update(0.0, np.array([1.0, 0.1]), np.array([0.5, 0.0]))
    >>> tracker.update_block(np.array([1.0, 2.0]), np.array([[0.3, 0.1], [0.1, 0.5]]), np.zeros((2, 2)))
    >>> [(m.settled, m.settling_time_s, m.peak_accel) for m in tracker.results(np.array([1.0, 0.0]))]
    [(True, 1.5, 0.5), (False, None, 0.0)]
    """

    def __init__(self, n: int, band: float = SETTLING_BAND) -> None:
        self.band = band
        self.n = n
        self.prev_t: float | None = None
        self.prev_abs = np.zeros(n)
        self.prev_outside = np.zeros(n, dtype=bool)
        self.settle = np.full(n, np.nan)
        self.sq_sum = np.zeros(n)
        self.count = np.zeros(n)
        self.peak = np.zeros(n)
        self.initial_sign = np.zeros(n)
        self.overshoot = np.zeros(n)
        self.last_e = np.zeros(n)
        self.last_t = 0.0

    def update(self, t: float, e: np.ndarray, a_u: np.ndarray) -> None:
        """Add the sample at time ``t`` (errors ``e`` and lateral accelerations ``a_u`` of every case)."""
        self.update_block(np.array([t], dtype=float), np.reshape(e, (1, -1)), np.reshape(a_u, (1, -1)))

    def update_block(self, t: np.ndarray, e: np.ndarray, a_u: np.ndarray) -> None:
        """Add ``m`` consecutive samples: ``t`` of shape (m,), ``e`` and ``a_u`` of shape (m, n)."""
        t = np.asarray(t, dtype=float)
        e = np.broadcast_to(np.asarray(e, dtype=float), (t.size, self.n))
        a_u = np.broadcast_to(np.asarray(a_u, dtype=float), (t.size, self.n))
        abs_e = np.abs(e)
        outside = abs_e > self.band
        first = self.prev_t is None
        if first:
            self.initial_sign = np.sign(e[0])
            self.settle = np.where(outside[0], np.nan, t[0])
            times, abs_all, out_all = t, abs_e, outside
        else:
            times = np.concatenate([[self.prev_t], t])
            abs_all = np.vstack([self.prev_abs, abs_e])
            out_all = np.vstack([self.prev_outside, outside])
        m = times.size
        any_out = out_all.any(axis=0)
        last_out = np.where(any_out, m - 1 - np.argmax(out_all[::-1], axis=0), -1)
        cols = np.arange(self.n)
        inside_at_end = last_out < m - 1
        crossing_case = any_out & inside_at_end
        lo = np.clip(last_out, 0, m - 2) if m > 1 else np.zeros(self.n, dtype=int)
        if m > 1:
            a, b = abs_all[lo, cols], abs_all[lo + 1, cols]
            span = a - b
            frac = np.where(span > 0, (a - self.band) / np.where(span > 0, span, 1.0), 1.0)
            crossing = times[lo] + (times[lo + 1] - times[lo]) * np.clip(frac, 0.0, 1.0)
            self.settle = np.where(crossing_case, crossing, self.settle)
        self.settle = np.where(out_all[-1], np.nan, self.settle)
        # RMS after settling: samples of this block after the last outside one.
        offset = 0 if first else 1
        block_index = np.arange(t.size)[:, None]
        after = block_index > (last_out - offset)[None, :]
        sq = np.sum(np.where(after, e * e, 0.0), axis=0)
        cnt = np.sum(after, axis=0).astype(float)
        reset = any_out & (last_out - offset >= 0)
        self.sq_sum = np.where(reset, sq, self.sq_sum + sq)
        self.count = np.where(reset, cnt, self.count + cnt)
        self.peak = np.maximum(self.peak, np.max(np.abs(a_u), axis=0))
        signed = np.where(self.initial_sign != 0, -self.initial_sign * e, 0.0)
        self.overshoot = np.maximum(self.overshoot, np.max(signed, axis=0))
        self.prev_t, self.prev_abs, self.prev_outside = float(t[-1]), abs_e[-1].copy(), outside[-1].copy()
        self.last_e, self.last_t = e[-1].copy(), float(t[-1])

    def results(self, effort: np.ndarray, start_time: float = 0.0) -> list[Metrics]:
        """The :class:`Metrics` of every case, given the integrated control effort of each."""
        effort = np.broadcast_to(np.asarray(effort, dtype=float), (self.n,))
        out = []
        for i in range(self.n):
            settled = bool(np.isfinite(self.settle[i]))
            rms = math.sqrt(self.sq_sum[i] / self.count[i]) if settled and self.count[i] > 0 else None
            out.append(
                Metrics(
                    settled=settled,
                    settling_time_s=float(self.settle[i] - start_time) if settled else None,
                    control_effort=float(effort[i]),
                    peak_accel=float(self.peak[i]),
                    overshoot_m=float(self.overshoot[i]),
                    rms_error_after_settling_m=rms,
                    final_error_m=float(self.last_e[i]),
                    duration_s=float(self.last_t - start_time),
                )
            )
        return out


def metrics_from_history(
    t: np.ndarray,
    e: np.ndarray,
    a_u: np.ndarray,
    effort: float,
    band: float = SETTLING_BAND,
    phi: np.ndarray | None = None,
    saturated: np.ndarray | None = None,
) -> Metrics:
    """The :class:`Metrics` of one recorded run (samples ``t``, ``e``, ``a_u``; integrated ``effort``).

    Parameters
    ----------
    t, e, a_u
        Sample times (s), tracking errors (m) and lateral accelerations (m/s²).
    effort
        The integrated control effort ∫a_u² dt of the run (m²/s³).
    band
        Half-width of the settling band (m).
    phi
        The bank flown at each sample (rad); with it the bank metrics are filled.
    saturated
        1 where the commanded bank was clipped, else 0 (with ``phi``).

    Returns
    -------
    Metrics
        Settling time (the band crossing interpolated between samples), effort, peaks, overshoot, errors.

    Examples
    --------
    >>> m = metrics_from_history(np.array([0.0, 1.0, 2.0]), np.array([1.0, 0.3, 0.1]), np.array([0.5, -2.0, 0.1]), 3.0)
    >>> m.settled, m.settling_time_s, m.peak_accel, m.final_error_m
    (True, 1.5, 2.0, 0.1)
    """
    tracker = MetricTracker(1, band)
    tracker.update_block(np.asarray(t, dtype=float), np.reshape(e, (-1, 1)), np.reshape(a_u, (-1, 1)))
    metrics = tracker.results(np.array([effort]), start_time=float(t[0]))[0]
    if phi is None:
        return metrics
    return with_bank(metrics, float(np.max(np.abs(phi))), float(np.mean(saturated)) if saturated is not None else None)


def with_bank(metrics: Metrics, peak_bank_rad: float, saturation_fraction: float | None) -> Metrics:
    """``metrics`` with the bank metrics set: the peak |φ| (given in radians, stored in degrees) and the saturated fraction.

    Parameters
    ----------
    metrics
        The metrics of the run.
    peak_bank_rad
        The largest |φ| flown, radians.
    saturation_fraction
        Fraction of the samples at which the bank command was clipped, or ``None``.

    Returns
    -------
    Metrics
        A copy of ``metrics`` with ``peak_bank_deg`` and ``bank_saturation_fraction`` set.

    Examples
    --------
    >>> import math
    >>> m = with_bank(Metrics(True, 1.5, 3.0, 2.0, 0.0, 0.1, 0.1, 2.0), math.radians(30.0), 0.25)
    >>> round(m.peak_bank_deg, 9), m.bank_saturation_fraction
    (30.0, 0.25)
    """
    return dataclasses.replace(
        metrics,
        peak_bank_deg=math.degrees(peak_bank_rad),
        bank_saturation_fraction=None if saturation_fraction is None else float(saturation_fraction),
    )


__all__ = ["SETTLING_BAND", "MetricTracker", "Metrics", "metrics_from_history", "with_bank"]
