"""The vehicle model: planar kinematics in steady wind (2) and the first-order course model (3).

Written once against an array namespace ``xp`` (``numpy`` or ``casadi``) so that the simulator and
the optimal-control problem use the same equations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError


@dataclass(frozen=True)
class Model:
    """Airspeed, steady wind and the optional lateral-acceleration limit.

    Attributes
    ----------
    airspeed
        v_a in m/s (> 0).
    wind_speed
        v_w in m/s, ``0 <= v_w < v_a``.
    wind_direction
        ψ_w in radians, the direction the air moves toward, from +x counter-clockwise.
    a_max
        Limit on |a_u| = |v_g χ̇| in m/s² (minimum turn radius v_g²/a_max); ``None`` for none (the paper).
    bank_limit
        Limit φ_max on the bank angle of a coordinated turn, radians in (0, π/2); ``None`` for none (the paper).
    roll_tau
        Time constant τ_φ of a first-order roll lag, s; 0 for an instantaneous bank (the default).
    """

    airspeed: float = 10.0
    wind_speed: float = 5.0
    wind_direction: float = math.radians(30.0)
    a_max: float | None = None
    bank_limit: float | None = None
    roll_tau: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.airspeed) and self.airspeed > 0):
            raise ParameterError(f"airspeed must be positive, got {self.airspeed:g} m/s")
        if not (math.isfinite(self.wind_speed) and self.wind_speed >= 0):
            raise ParameterError(f"wind speed must be non-negative, got {self.wind_speed:g} m/s")
        if self.wind_speed >= self.airspeed:
            raise ParameterError(
                f"wind speed {self.wind_speed:g} m/s is at or above the airspeed {self.airspeed:g} m/s: "
                "some courses cannot be flown (v_g <= 0)"
            )
        if not math.isfinite(self.wind_direction):
            raise ParameterError("wind direction must be finite")
        if self.a_max is not None and not (math.isfinite(self.a_max) and self.a_max > 0):
            raise ParameterError(f"a_max must be positive, got {self.a_max:g} m/s^2")
        if self.bank_limit is not None and not (math.isfinite(self.bank_limit) and 0 < self.bank_limit < math.pi / 2):
            raise ParameterError(f"bank limit must be between 0 and 90 degrees, got {math.degrees(self.bank_limit):g} deg")
        if not (math.isfinite(self.roll_tau) and self.roll_tau >= 0):
            raise ParameterError(f"roll time constant must be non-negative, got {self.roll_tau:g} s")

    @classmethod
    def from_degrees(cls, airspeed: float, wind_speed: float, wind_direction_deg: float, a_max: float | None = None) -> Model:
        """A model with the wind direction given in degrees."""
        return cls(airspeed, wind_speed, math.radians(wind_direction_deg), a_max)

    @property
    def wind(self) -> tuple[float, float]:
        """(w_x, w_y) in m/s."""
        return self.wind_speed * math.cos(self.wind_direction), self.wind_speed * math.sin(self.wind_direction)


def ground_speed(chi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """v_g along course chi from the wind triangle: ``w·c + sqrt(v_a² - (w×c)²)``, c = (cos chi, sin chi).

    Positive for every course when the wind speed is below the airspeed (checked by :class:`Model`).
    """
    c, s = xp.cos(chi), xp.sin(chi)
    along = wind_x * c + wind_y * s
    cross = wind_x * s - wind_y * c
    return along + xp.sqrt(airspeed**2 - cross**2)


def heading(chi: Any, v_g: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """Air-relative heading ψ_a that gives course chi (eq. (2) solved for ψ_a)."""
    atan2 = getattr(xp, "atan2", None) or xp.arctan2
    return atan2(v_g * xp.sin(chi) - wind_y, v_g * xp.cos(chi) - wind_x)


#: Standard gravity, m/s².
GRAVITY = 9.80665


def crab_cosine(chi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """cos(χ − ψ), ψ the air-relative heading that gives course χ: ``sqrt(v_a² − (w×c)²) / v_a`` (> 0 below v_w < v_a)."""
    cross = wind_x * xp.sin(chi) - wind_y * xp.cos(chi)
    return xp.sqrt(airspeed**2 - cross**2) / airspeed


def bank_command(chi_dot: Any, v_g: Any, cos_crab: Any, xp: Any = np) -> Any:
    """The bank φ_c = atan(v_g χ̇ / (g cos(χ − ψ))) of a coordinated turn that gives course rate χ̇ (radians)."""
    atan = getattr(xp, "atan", None) or xp.arctan
    return atan(v_g * chi_dot / (GRAVITY * cos_crab))


def bank_course_rate(phi: Any, v_g: Any, cos_crab: Any, xp: Any = np) -> Any:
    """χ̇ = (g / v_g) tan φ cos(χ − ψ): the course rate a coordinated turn at bank φ gives (rad/s)."""
    return GRAVITY / v_g * xp.tan(phi) * cos_crab


def course_rate(chi: Any, chi_c: Any, alpha: Any, v_g: Any, a_max: float | None = None, xp: Any = np) -> Any:
    """χ̇ = α(χ_c − χ) (eq. (3)), clipped to ±a_max/v_g when a lateral-acceleration limit is set."""
    rate = alpha * (chi_c - chi)
    if a_max is None:
        return rate
    limit = a_max / v_g
    if xp is np:
        return np.clip(rate, -limit, limit)
    if xp is math:
        return max(-limit, min(limit, rate))
    return xp.fmin(xp.fmax(rate, -limit), limit)


def kinematics(chi: Any, v_g: Any, xp: Any = np) -> tuple[Any, Any]:
    """(ẋ, ẏ) = v_g (cos chi, sin chi) (eq. (2))."""
    return v_g * xp.cos(chi), v_g * xp.sin(chi)
