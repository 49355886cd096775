"""Metrics of a guided run on an airframe: settling to ±2 m and ±5 m, the error after settling, the bank, excursions.

The paper's ±0.2 m band is too fine for a 6-DoF airframe (one slow excursion of a few decimetres pushes it
past the horizon), so a run is judged by its settling to **±2 m** and **±5 m**, the RMS and largest |e| after
it settled to ±2 m, and the bank it needed. A band the run ends outside was not settled into: ``None``,
never a number.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: The settling bands, metres.
BANDS = (2.0, 5.0)


def settling_time(t: np.ndarray, e: np.ndarray, band: float) -> float | None:
    """The first time after which ``|e| <= band`` to the end (interpolated), or ``None`` if the last sample is outside."""
    outside = np.abs(e) > band
    if outside[-1]:
        return None
    if not outside.any():
        return float(t[0])
    i = int(np.flatnonzero(outside)[-1])  # last sample outside; i + 1 is inside
    a, b = abs(e[i]), abs(e[i + 1])
    frac = (a - band) / (a - b) if a != b else 1.0
    return float(t[i] + frac * (t[i + 1] - t[i]))


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one run (s, m, deg, m/s); ``None`` where a value does not exist.

    Attributes
    ----------
    settling_time_2m_s, settling_time_5m_s
        First time after which |e| stays within 2 m / 5 m to the end.
    rms_after_settling_m, max_after_settling_m
        RMS and largest |e| after settling to ±2 m.
    bank_saturation_fraction
        Fraction of the run with the bank command at the limit (kinematic: the bank the law asks for beyond it).
    peak_bank_deg
        Largest |bank| flown (kinematic: the bank of a coordinated turn at the course rate flown).
    final_error_m
        |e| at the end.
    rms_final_third_m, max_final_third_m
        RMS and largest |e| over the last third of the run, settled or not (the steady error; the largest |e|
        after settling to ±2 m is at most 2 m by construction, this one is not).
    altitude_excursion_m, airspeed_excursion_mps, peak_sideslip_deg
        6-DoF only: the largest departure from the trimmed altitude and airspeed, and the largest |β|.
    """

    settling_time_2m_s: float | None
    settling_time_5m_s: float | None
    rms_after_settling_m: float | None
    max_after_settling_m: float | None
    bank_saturation_fraction: float
    peak_bank_deg: float
    final_error_m: float
    rms_final_third_m: float = 0.0
    max_final_third_m: float = 0.0
    altitude_excursion_m: float | None = None
    airspeed_excursion_mps: float | None = None
    peak_sideslip_deg: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        return asdict(self)


def run_metrics(
    t: np.ndarray,
    e: np.ndarray,
    bank: np.ndarray,
    saturated: np.ndarray,
    altitude: np.ndarray | None = None,
    airspeed: np.ndarray | None = None,
    beta: np.ndarray | None = None,
    targets: tuple[float, float] | None = None,
) -> RunMetrics:
    """:class:`RunMetrics` from histories (``bank``, ``beta`` in rad; ``targets`` = trimmed altitude and airspeed)."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    s2, s5 = (settling_time(t, e, band) for band in BANDS)
    rms = peak = None
    if s2 is not None:
        after = np.abs(e[t >= s2])
        if after.size:
            rms, peak = float(np.sqrt(np.mean(after**2))), float(np.max(after))
    tail = e[t >= t[0] + (t[-1] - t[0]) * 2.0 / 3.0]
    extra: dict[str, float] = {}
    if altitude is not None and targets is not None:
        extra["altitude_excursion_m"] = float(np.max(np.abs(np.asarray(altitude) - targets[0])))
    if airspeed is not None and targets is not None:
        extra["airspeed_excursion_mps"] = float(np.max(np.abs(np.asarray(airspeed) - targets[1])))
    if beta is not None:
        extra["peak_sideslip_deg"] = math.degrees(float(np.max(np.abs(beta))))
    return RunMetrics(
        settling_time_2m_s=s2,
        settling_time_5m_s=s5,
        rms_after_settling_m=rms,
        max_after_settling_m=peak,
        bank_saturation_fraction=float(np.mean(np.asarray(saturated, bool))),
        peak_bank_deg=math.degrees(float(np.max(np.abs(bank)))),
        final_error_m=float(abs(e[-1])),
        rms_final_third_m=float(np.sqrt(np.mean(tail**2))),
        max_final_third_m=float(np.max(np.abs(tail))),
        **extra,
    )


__all__ = ["BANDS", "RunMetrics", "run_metrics", "settling_time"]
