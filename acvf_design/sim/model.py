"""The vehicle model: planar kinematics in steady wind (2) and the first-order course model (3).

Written once against an array namespace ``xp`` (``numpy`` or ``casadi``) so that the simulator and
the optimal-control problem use the same equations.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError

#: Largest airspeed (m/s) a model takes: about Mach 3, far above any UAV, well below where the runs overflow.
MAX_AIRSPEED = 1000.0
#: Largest wind a model takes, as a multiple of its airspeed (winds from the airspeed up fly the heading form).
MAX_WIND_RATIO = 1.5


@dataclass(frozen=True)
class Model:
    """Airspeed, steady wind and the optional lateral-acceleration limit.

    Attributes
    ----------
    airspeed
        v_a in m/s, ``0 < v_a <=`` :data:`MAX_AIRSPEED`.
    wind_speed
        v_w in m/s, ``0 <= v_w <=`` :data:`MAX_WIND_RATIO` ``v_a``. From the airspeed up some courses cannot
        be flown and others two ways, so the course is no longer a state: such a wind is flown in the
        *heading form* (:attr:`heading_form`), whose state is the air-relative heading ψ, and needs a bank limit.
    wind_direction
        ψ_w in radians, the direction the air moves toward, from +x counter-clockwise.
    a_max
        Limit on |a_u| = |v_g χ̇| in m/s² (minimum turn radius v_g²/a_max); ``None`` for none (the paper).
    bank_limit
        Limit φ_max on the bank angle of a coordinated turn, radians in (0, π/2); ``None`` for none (the paper).
    roll_tau
        Time constant τ_φ of a first-order roll lag, s; 0 for an instantaneous bank (the default).
    roll_rate_limit
        Largest roll rate |φ̇| the lag flies, rad/s; ``None`` for none. Needs ``roll_tau > 0``.
    roll_delay
        Transport delay T_d of the bank command, s (first-order Padé, :func:`roll_rates`); 0 for none.
        Needs ``roll_tau > 0``.

    Examples
    --------
    >>> import math
    >>> model = Model(airspeed=15.0, wind_speed=3.0, wind_direction=math.radians(90), bank_limit=math.radians(30))
    >>> model.airspeed, model.wind_speed
    (15.0, 3.0)
    >>> Model(airspeed=10.0, wind_speed=12.0, bank_limit=math.radians(30)).heading_form
    True
    >>> Model(airspeed=10.0, wind_speed=12.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: wind speed 12 m/s is at or above the airspeed 10 m/s: it is flown in the heading form, which needs a bank limit (a course-rate command at a 90 deg crab asks for an unbounded bank)
    """

    airspeed: float = 10.0
    wind_speed: float = 5.0
    wind_direction: float = math.radians(30.0)
    a_max: float | None = None
    bank_limit: float | None = None
    roll_tau: float = 0.0
    roll_rate_limit: float | None = None
    roll_delay: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.airspeed) and self.airspeed > 0):
            raise ParameterError(f"airspeed must be positive, got {self.airspeed:g} m/s")
        if self.airspeed > MAX_AIRSPEED:
            raise ParameterError(f"airspeed {self.airspeed:g} m/s is above {MAX_AIRSPEED:g} m/s, the largest this planar model takes")
        if not (math.isfinite(self.wind_speed) and self.wind_speed >= 0):
            raise ParameterError(f"wind speed must be non-negative, got {self.wind_speed:g} m/s")
        if self.wind_speed > MAX_WIND_RATIO * self.airspeed:
            raise ParameterError(
                f"wind speed {self.wind_speed:g} m/s is above {MAX_WIND_RATIO:g} x the airspeed {self.airspeed:g} m/s, the most the models fly"
            )
        if self.wind_speed >= self.airspeed and self.bank_limit is None:
            raise ParameterError(
                f"wind speed {self.wind_speed:g} m/s is at or above the airspeed {self.airspeed:g} m/s: it is flown in the heading form, "
                "which needs a bank limit (a course-rate command at a 90 deg crab asks for an unbounded bank)"
            )
        if not math.isfinite(self.wind_direction):
            raise ParameterError("wind direction must be finite")
        if self.a_max is not None and not (math.isfinite(self.a_max) and self.a_max > 0):
            raise ParameterError(f"a_max must be positive, got {self.a_max:g} m/s^2")
        if self.a_max is not None and self.wind_speed >= self.airspeed:
            raise ParameterError("a_max is not flown in the heading form (a wind at or above the airspeed): limit the bank instead")
        if self.bank_limit is not None and not (math.isfinite(self.bank_limit) and 0 < self.bank_limit < math.pi / 2):
            raise ParameterError(f"bank limit must be between 0 and 90 degrees, got {math.degrees(self.bank_limit):g} deg")
        if not (math.isfinite(self.roll_tau) and self.roll_tau >= 0):
            raise ParameterError(f"roll time constant must be non-negative, got {self.roll_tau:g} s")
        if self.roll_rate_limit is not None and not (math.isfinite(self.roll_rate_limit) and self.roll_rate_limit > 0):
            raise ParameterError(f"roll rate limit must be positive, got {math.degrees(self.roll_rate_limit):g} deg/s")
        if not (math.isfinite(self.roll_delay) and self.roll_delay >= 0):
            raise ParameterError(f"roll delay must be non-negative, got {self.roll_delay:g} s")
        if self.roll_tau == 0 and (self.roll_rate_limit is not None or self.roll_delay > 0):
            raise ParameterError("a roll rate limit or a roll delay needs a roll time constant (roll_tau > 0): the bank is a state only with a lag")

    @property
    def heading_form(self) -> bool:
        """Whether the runs' state is the heading ψ rather than the course χ: a wind at or above the airspeed."""
        return self.wind_speed >= self.airspeed

    def without_lag(self) -> Model:
        """This model with the bank following the command at once (no roll lag, rate limit or delay).

        Returns
        -------
        Model
            ``self`` where it has no roll lag, else a copy with ``roll_tau = 0``, no rate limit and no delay.

        Examples
        --------
        >>> Model(roll_tau=0.5, roll_delay=0.1).without_lag() == Model()
        True
        """
        if not self.lagged:
            return self
        return dataclasses.replace(self, roll_tau=0.0, roll_rate_limit=None, roll_delay=0.0)

    @property
    def lagged(self) -> bool:
        """Whether the bank is a state (``roll_tau > 0``): the runs then carry φ (and the delay's state)."""
        return self.roll_tau > 0

    @classmethod
    def from_degrees(
        cls,
        airspeed: float,
        wind_speed: float,
        wind_direction_deg: float,
        a_max: float | None = None,
        *,
        bank_limit_deg: float | None = None,
        roll_tau: float = 0.0,
        roll_rate_limit_deg_s: float | None = None,
        roll_delay: float = 0.0,
    ) -> Model:
        """A model with the wind direction and the bank limit given in degrees.

        The angles are converted with :func:`math.radians`; everything else is passed on to
        :class:`Model` as it is, which checks the values.

        Parameters
        ----------
        airspeed
            v_a in m/s, ``0 < v_a <=`` :data:`MAX_AIRSPEED`.
        wind_speed
            v_w in m/s, ``0 <= v_w <= 1.5 v_a`` (from ``v_a`` up with a bank limit).
        wind_direction_deg
            ψ_w in degrees, the direction the air moves toward, from +x counter-clockwise.
        a_max
            Limit on |a_u| = |v_g χ̇| in m/s²; ``None`` for none.
        bank_limit_deg
            Limit φ_max on the bank angle of a coordinated turn, degrees in (0, 90); ``None`` for none.
        roll_tau
            Time constant τ_φ of the first-order roll lag, s; 0 for an instantaneous bank.
        roll_rate_limit_deg_s
            Largest roll rate, degrees per second; ``None`` for none.
        roll_delay
            Transport delay of the bank command, s.

        Returns
        -------
        Model
            The model, with :attr:`wind_direction` and :attr:`bank_limit` in radians.

        Raises
        ------
        ParameterError
            For a value :class:`Model` refuses (for example a wind at or above the airspeed).

        Examples
        --------
        >>> import math
        >>> model = Model.from_degrees(15.0, 3.0, 90.0, bank_limit_deg=30.0, roll_tau=0.2)
        >>> model.wind_direction == math.radians(90.0), model.bank_limit == math.radians(30.0)
        (True, True)
        >>> model.a_max, model.roll_tau
        (None, 0.2)
        """
        bank = None if bank_limit_deg is None else math.radians(bank_limit_deg)
        rate = None if roll_rate_limit_deg_s is None else math.radians(roll_rate_limit_deg_s)
        return cls(airspeed, wind_speed, math.radians(wind_direction_deg), a_max, bank, roll_tau, rate, roll_delay)

    @property
    def wind(self) -> tuple[float, float]:
        """(w_x, w_y) in m/s."""
        return self.wind_speed * math.cos(self.wind_direction), self.wind_speed * math.sin(self.wind_direction)


def ground_speed(chi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """v_g along course chi from the wind triangle: ``w·c + sqrt(v_a² - (w×c)²)``, c = (cos chi, sin chi).

    Positive for every course when the wind speed is below the airspeed (checked by :class:`Model`).

    Parameters
    ----------
    chi
        Course χ, radians from +x counter-clockwise (a float, an array or a symbol).
    airspeed
        v_a in m/s.
    wind_x, wind_y
        The wind components w_x, w_y in m/s.
    xp
        Array namespace (``numpy``, ``math``, ``casadi``, ...) whose ``cos``, ``sin`` and ``sqrt`` are used.

    Returns
    -------
    Any
        The ground speed v_g in m/s, of the kind of ``chi``.

    Examples
    --------
    >>> float(ground_speed(0.0, 10.0, 3.0, 0.0))  # tailwind: v_a + v_w
    13.0
    >>> float(ground_speed(0.0, 10.0, 0.0, 6.0))  # crosswind: sqrt(10² - 6²)
    8.0
    """
    c, s = xp.cos(chi), xp.sin(chi)
    along = wind_x * c + wind_y * s
    cross = wind_x * s - wind_y * c
    return along + xp.sqrt(airspeed**2 - cross**2)


def heading(chi: Any, v_g: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """Air-relative heading ψ_a that gives course chi (eq. (2) solved for ψ_a).

    Parameters
    ----------
    chi
        Course χ, radians.
    v_g
        The ground speed along ``chi`` (m/s), from :func:`ground_speed`.
    airspeed
        v_a in m/s (unused by the formula: the wind-triangle functions share one signature).
    wind_x, wind_y
        The wind components w_x, w_y in m/s.
    xp
        Array namespace whose ``atan2`` (or ``arctan2``), ``sin`` and ``cos`` are used.

    Returns
    -------
    Any
        ψ_a in radians, in (−π, π].

    Examples
    --------
    >>> v_g = ground_speed(0.0, 10.0, 0.0, 6.0)
    >>> round(float(heading(0.0, v_g, 10.0, 0.0, 6.0)), 6)  # crab into a wind from the left: atan2(-6, 8)
    -0.643501
    """
    atan2 = getattr(xp, "atan2", None) or xp.arctan2
    return atan2(v_g * xp.sin(chi) - wind_y, v_g * xp.cos(chi) - wind_x)


#: Standard gravity, m/s².
GRAVITY = 9.80665


def crab_cosine(chi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> Any:
    """cos(χ − ψ), ψ the air-relative heading that gives course χ: ``sqrt(v_a² − (w×c)²) / v_a`` (> 0 below v_w < v_a).

    Parameters
    ----------
    chi
        Course χ, radians.
    airspeed
        v_a in m/s.
    wind_x, wind_y
        The wind components w_x, w_y in m/s.
    xp
        Array namespace whose ``sin``, ``cos`` and ``sqrt`` are used.

    Returns
    -------
    Any
        The cosine of the crab angle, in (0, 1].

    Examples
    --------
    >>> float(crab_cosine(0.0, 10.0, 0.0, 6.0))  # 8/10
    0.8
    >>> float(crab_cosine(0.0, 10.0, 3.0, 0.0))  # no crab in a tailwind
    1.0
    """
    cross = wind_x * xp.sin(chi) - wind_y * xp.cos(chi)
    return xp.sqrt(airspeed**2 - cross**2) / airspeed


def bank_command(chi_dot: Any, v_g: Any, cos_crab: Any, xp: Any = np) -> Any:
    """The bank φ_c = atan(v_g χ̇ / (g cos(χ − ψ))) of a coordinated turn that gives course rate χ̇ (radians).

    Parameters
    ----------
    chi_dot
        Course rate χ̇, rad/s.
    v_g
        Ground speed, m/s.
    cos_crab
        cos(χ − ψ) from :func:`crab_cosine`.
    xp
        Array namespace whose ``atan`` (or ``arctan``) is used.

    Returns
    -------
    Any
        The bank angle φ_c in radians, in (−π/2, π/2).

    Examples
    --------
    >>> import math
    >>> round(math.degrees(bank_command(GRAVITY / 10.0, 10.0, 1.0)), 6)  # v_g χ̇ = g: 45 degrees
    45.0
    """
    atan = getattr(xp, "atan", None) or xp.arctan
    return atan(v_g * chi_dot / (GRAVITY * cos_crab))


def bank_course_rate(phi: Any, v_g: Any, cos_crab: Any, xp: Any = np) -> Any:
    """χ̇ = (g / v_g) tan φ cos(χ − ψ): the course rate a coordinated turn at bank φ gives (rad/s)."""
    return GRAVITY / v_g * xp.tan(phi) * cos_crab


def _clip(value: Any, limit: Any, xp: Any) -> Any:
    """``value`` clipped to ``±limit`` in the namespace ``xp`` (NumPy, ``math``, CasADi or SymPy)."""
    if xp is np:
        return np.clip(value, -limit, limit)
    if xp is math:
        return max(-limit, min(limit, value))
    return xp.fmin(xp.fmax(value, -limit), limit)


def commanded_rate(chi: Any, chi_c: Any, alpha: Any, v_g: Any, cos_crab: Any = None, a_cmd: Any = None) -> Any:
    """The course rate a law commands (rad/s): α(χ_c − χ), or for a law that commands a bank, a_cmd cos(χ − ψ) / v_g.

    A law that commands the bank φ_c = atan(a_cmd / g) of a coordinated turn (ArduPilot's L1, PX4's NPFG,
    Paparazzi's GVF: an output ``a_cmd`` in m/s²) is realised as that bank, whose course rate is
    (g / v_g) tan φ_c cos(χ − ψ) = a_cmd cos(χ − ψ) / v_g with the true wind's crab angle.
    """
    if a_cmd is None:
        return alpha * (chi_c - chi)
    if cos_crab is None:
        raise ValueError("a bank command (a_cmd) needs cos_crab (crab_cosine(chi, v_a, w_x, w_y))")
    return a_cmd * cos_crab / v_g


def course_rate(
    chi: Any,
    chi_c: Any,
    alpha: Any,
    v_g: Any,
    a_max: Any = None,
    xp: Any = np,
    *,
    bank_limit: Any = None,
    cos_crab: Any = None,
    phi: Any = None,
    a_cmd: Any = None,
) -> Any:
    """The course rate the vehicle flies for the command ``chi_c`` (rad/s): the one realisation of every law.

    χ̇_c = :func:`commanded_rate` is each law's commanded course rate: α(χ_c − χ) (eq. (3)), or
    a_cmd cos(χ − ψ)/v_g for a law that commands a bank. With ``bank_limit`` φ_max it is flown as a
    coordinated turn at bank φ = clip(φ_c, ±φ_max), φ_c = atan(v_g χ̇_c / (g cos(χ − ψ))), which is
    exactly χ̇_c clipped to ±(g / v_g) tan φ_max cos(χ − ψ) (the form used here, so a run that never
    reaches the limit is the unlimited run to the last bit). With ``phi`` (the bank state of a roll lag)
    the rate is the turn at that bank, (g / v_g) tan φ cos(χ − ψ). ``a_max`` then clips |v_g χ̇| to
    a_max (the older lateral-acceleration limit).

    Parameters
    ----------
    chi, chi_c, alpha, v_g
        Course and commanded course (rad), the course-model constant α (1/s), the ground speed (m/s).
    a_max
        Limit on |a_u| (m/s²), or ``None``.
    xp
        Array namespace: ``numpy``, ``math``, ``casadi`` or a symbolic one with ``fmin``/``fmax``/``tan``.
    bank_limit
        φ_max in radians, or ``None`` (the paper's model: no limit).
    cos_crab
        cos(χ − ψ) from :func:`crab_cosine`; needed with ``bank_limit``, ``phi`` or ``a_cmd``.
    phi
        The bank actually flown (rad) when it is a state (roll lag); ``None`` when the bank follows the command at once.
    a_cmd
        The lateral acceleration (m/s²) whose bank atan(a_cmd / g) a bank-commanding law asks for; ``None`` for a course command.

    Returns
    -------
    Any
        The course rate χ̇ flown, rad/s.

    Raises
    ------
    ValueError
        With ``bank_limit``, ``phi`` or ``a_cmd`` but no ``cos_crab``.

    Examples
    --------
    >>> import math
    >>> course_rate(0.0, 0.5, 2.0, 10.0)  # α(χ_c − χ)
    1.0
    >>> limited = course_rate(0.0, 0.5, 2.0, 10.0, bank_limit=math.radians(30), cos_crab=1.0, xp=math)
    >>> round(limited, 6)  # (g / v_g) tan 30°
    0.566187
    """
    if (bank_limit is not None or phi is not None) and cos_crab is None:
        raise ValueError("course_rate needs cos_crab (crab_cosine(chi, v_a, w_x, w_y)) with a bank limit or a bank state")
    if phi is not None:
        rate = bank_course_rate(phi, v_g, cos_crab, xp)
    else:
        rate = commanded_rate(chi, chi_c, alpha, v_g, cos_crab, a_cmd)
        if bank_limit is not None:
            rate = _clip(rate, GRAVITY / v_g * xp.tan(bank_limit) * cos_crab, xp)
    if a_max is None:
        return rate
    return _clip(rate, a_max / v_g, xp)


def bank_target(
    chi: Any, chi_c: Any, alpha: Any, v_g: Any, cos_crab: Any, bank_limit: Any = None, xp: Any = np, a_cmd: Any = None
) -> Any:
    """clip(φ_c, ±φ_max): the bank a roll lag converges to, φ_c = :func:`bank_command` of :func:`commanded_rate` (rad).

    Parameters
    ----------
    chi, chi_c
        Course and commanded course, radians.
    alpha
        The course-model constant α, 1/s.
    v_g
        Ground speed, m/s.
    cos_crab
        cos(χ − ψ) from :func:`crab_cosine`.
    bank_limit
        φ_max in radians, or ``None`` for no limit.
    xp
        Array namespace (``numpy``, ``math``, ``casadi``, ...).
    a_cmd
        The lateral acceleration (m/s²) a bank-commanding law asks for; ``None`` for a course command.

    Returns
    -------
    Any
        The target bank in radians.

    Examples
    --------
    >>> import math
    >>> round(math.degrees(bank_target(0.0, 1.0, 1.0, 10.0, 1.0)), 4)  # atan(10 / g): unlimited
    45.5593
    >>> round(math.degrees(bank_target(0.0, 1.0, 1.0, 10.0, 1.0, bank_limit=math.radians(30))), 4)
    30.0
    """
    phi_c = bank_command(commanded_rate(chi, chi_c, alpha, v_g, cos_crab, a_cmd), v_g, cos_crab, xp)
    return phi_c if bank_limit is None else _clip(phi_c, bank_limit, xp)


def roll_rate(phi: Any, target: Any, roll_tau: float) -> Any:
    """φ̇ = (target − φ) / τ_φ: the first-order roll lag (rad/s).

    Parameters
    ----------
    phi
        The bank flown, radians.
    target
        The bank the lag converges to (:func:`bank_target`), radians.
    roll_tau
        The time constant τ_φ, s (positive).

    Returns
    -------
    Any
        The roll rate φ̇ in rad/s.

    Examples
    --------
    >>> roll_rate(0.1, 0.5, 0.2)
    2.0
    """
    return (target - phi) / roll_tau


def roll_rates(
    phi: Any,
    delay_state: Any,
    target: Any,
    roll_tau: Any,
    rate_limit: Any = None,
    delay: Any = 0.0,
    bank_limit: Any = None,
    xp: Any = np,
) -> tuple[Any, Any]:
    """(φ̇, ḋ): the roll dynamics of :class:`Model`, a lag with an optional rate limit behind an optional delay.

    The delay T_d is a first-order Padé approximant, exp(−sT_d) ≈ (1 − sT_d/2)/(1 + sT_d/2), written
    with one state d: ḋ = 2(φ_t − d)/T_d and the delayed target 2d − φ_t (clipped to ±φ_max). The bank
    then follows it, φ̇ = clip((φ_delayed − φ)/τ_φ, ±p_max). Without a delay ḋ = 0 and φ_delayed = φ_t.

    Parameters
    ----------
    phi
        The bank flown, radians.
    delay_state
        The delay's state d, radians (0 wings level at the start); unused without a delay.
    target
        The bank the lag converges to (:func:`bank_target`), radians.
    roll_tau
        The time constant τ_φ, s (positive).
    rate_limit
        Largest |φ̇|, rad/s; ``None`` for none.
    delay
        T_d in s; 0 for none (a Python number: it selects the form).
    bank_limit
        φ_max in radians, applied to the delayed target too; ``None`` for none.
    xp
        Array namespace (``numpy``, ``math``, ``casadi`` or the symbolic one of :mod:`acvf_design.sim.closed_loop`).

    Returns
    -------
    tuple
        ``(phi_dot, delay_dot)`` in rad/s.

    Examples
    --------
    >>> roll_rates(0.1, 0.0, 0.5, 0.2)  # the plain lag: (0.5 - 0.1) / 0.2
    (2.0, 0.0)
    >>> import math
    >>> phi_dot, _ = roll_rates(0.0, 0.0, 0.5, 0.1, rate_limit=math.radians(90), xp=math)
    >>> round(math.degrees(phi_dot), 6)  # 5 rad/s asked, 90 deg/s flown
    90.0
    >>> roll_rates(0.0, 0.0, 0.5, 0.5, delay=0.1)  # Padé: the delayed target starts at 2d - target = -0.5
    (-1.0, 10.0)
    """
    if delay:
        delay_dot = 2.0 * (target - delay_state) / delay
        delayed = 2.0 * delay_state - target
        if bank_limit is not None:
            delayed = _clip(delayed, bank_limit, xp)
    else:
        delay_dot = 0.0 * phi
        delayed = target
    phi_dot = (delayed - phi) / roll_tau
    if rate_limit is not None:
        phi_dot = _clip(phi_dot, rate_limit, xp)
    return phi_dot, delay_dot


def bank_saturated(
    chi: Any, chi_c: Any, alpha: Any, v_g: Any, cos_crab: Any, bank_limit: Any, xp: Any = np, a_cmd: Any = None
) -> Any:
    """1.0 where the commanded bank is beyond the limit (the command is clipped), else 0.0; zero without a limit.

    Parameters
    ----------
    chi, chi_c
        Course and commanded course, radians.
    alpha
        The course-model constant α, 1/s.
    v_g
        Ground speed, m/s.
    cos_crab
        cos(χ − ψ) from :func:`crab_cosine`.
    bank_limit
        φ_max in radians, or ``None`` for no limit.
    xp
        Array namespace: ``numpy`` (an array of 0.0/1.0), ``math`` (a float) or a symbolic one with
        ``fabs``/``sign`` (a 0/1 expression).
    a_cmd
        The lateral acceleration (m/s²) a bank-commanding law asks for; ``None`` for a course command.

    Returns
    -------
    Any
        1.0 where the command is clipped by the bank limit, else 0.0.

    Examples
    --------
    >>> import math
    >>> bank_saturated(0.0, 1.0, 1.0, 10.0, 1.0, math.radians(30), xp=math)  # asks for 45.6 degrees
    1.0
    >>> bank_saturated(0.0, 0.1, 1.0, 10.0, 1.0, math.radians(30), xp=math)
    0.0
    """
    if bank_limit is None:
        return 0.0 * chi
    rate = commanded_rate(chi, chi_c, alpha, v_g, cos_crab, a_cmd)
    demand = abs(rate) if xp in (np, math) else xp.fabs(rate)
    limit = GRAVITY / v_g * xp.tan(bank_limit) * cos_crab
    if xp is np:
        return (demand > limit).astype(float)
    if xp is math:
        return 1.0 if demand > limit else 0.0
    return (1 + xp.sign(demand - limit)) / 2


def heading_course(psi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> tuple[Any, Any, Any]:
    """``(χ, v_g, cos(χ − ψ))`` of the heading ψ: the ground velocity v_a (cos ψ, sin ψ) + w (eq. (2) read forward).

    Defined for every heading and every wind: the heading form's state. ``cos(χ − ψ)`` is negative where
    the wind blows the aircraft backwards along its heading (possible only at or above the airspeed).

    Parameters
    ----------
    psi
        Air-relative heading ψ, radians from +x counter-clockwise.
    airspeed
        v_a in m/s.
    wind_x, wind_y
        The wind components w_x, w_y in m/s.
    xp
        Array namespace whose ``cos``, ``sin``, ``sqrt`` and ``atan2`` (or ``arctan2``) are used.

    Returns
    -------
    tuple
        The course χ (rad), the ground speed v_g (m/s) and cos(χ − ψ).

    Examples
    --------
    >>> chi, v_g, cos_crab = heading_course(0.0, 10.0, -15.0, 0.0)  # a headwind of 1.5 v_a: blown backwards
    >>> round(float(chi), 6), float(v_g), float(cos_crab)
    (3.141593, 5.0, -1.0)
    """
    atan2 = getattr(xp, "atan2", None) or xp.arctan2
    along = airspeed + wind_x * xp.cos(psi) + wind_y * xp.sin(psi)
    vx, vy = airspeed * xp.cos(psi) + wind_x, airspeed * xp.sin(psi) + wind_y
    v_g = xp.sqrt(vx * vx + vy * vy)
    return atan2(vy, vx), v_g, along / v_g


def start_heading(chi: float, airspeed: float, wind_x: float, wind_y: float) -> float:
    """The heading ψ that flies course ``chi`` in the wind, with a ground speed above zero (the heading form's start).

    Parameters
    ----------
    chi
        The start's course, radians.
    airspeed
        v_a in m/s.
    wind_x, wind_y
        The wind components in m/s.

    Returns
    -------
    float
        ψ in radians (the faster of the two headings where a wind above the airspeed allows two).

    Raises
    ------
    ParameterError
        Where no heading gives that course with v_g > 0 (the wind's cross component exceeds the airspeed,
        or a wind above the airspeed blows straight against it).

    Examples
    --------
    >>> import math
    >>> round(math.degrees(start_heading(math.pi / 2, 10.0, 12.0, 0.0)), 4)  # a 12 m/s wind at v_a = 10: course 90 deg is not flyable
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: the start's course 90 deg cannot be flown in a 12 m/s wind at 10 m/s airspeed (the cross wind exceeds the airspeed); start on a course the wind allows
    >>> round(math.degrees(start_heading(0.0, 10.0, 12.0, 0.0)), 4)  # downwind
    0.0
    """
    cross = wind_x * math.sin(chi) - wind_y * math.cos(chi)
    if abs(cross) > airspeed:
        reason = "the cross wind exceeds the airspeed"
    else:
        v_g = float(ground_speed(chi, airspeed, wind_x, wind_y, math))
        if v_g > 0:
            return float(heading(chi, v_g, airspeed, wind_x, wind_y, math))
        reason = "the wind blows against it faster than the airspeed"
    raise ParameterError(
        f"the start's course {math.degrees(chi):g} deg cannot be flown in a {math.hypot(wind_x, wind_y):g} m/s wind at {airspeed:g} m/s "
        f"airspeed ({reason}); start on a course the wind allows"
    )


def start_headings(chi: np.ndarray, airspeed: Any, wind_x: Any, wind_y: Any) -> tuple[np.ndarray, np.ndarray]:
    """:func:`start_heading` of every case at once: the headings, NaN where no heading flies the course, and where.

    Parameters
    ----------
    chi
        The starts' courses, radians.
    airspeed
        v_a in m/s (a number or one per case).
    wind_x, wind_y
        The wind components in m/s (numbers or one per case).

    Returns
    -------
    tuple of numpy.ndarray
        ``(psi, infeasible)``: the headings (rad; NaN where infeasible) and a boolean array.

    Examples
    --------
    >>> psi, infeasible = start_headings(np.array([0.0, np.pi / 2]), 10.0, 12.0, 0.0)
    >>> float(psi[0]), infeasible.tolist()
    (0.0, [False, True])
    """
    chi = np.asarray(chi, dtype=float)
    with np.errstate(invalid="ignore"):  # a cross wind above the airspeed: NaN, infeasible
        v_g = ground_speed(chi, airspeed, wind_x, wind_y)
    infeasible = ~(v_g > 0)
    psi = heading(chi, np.where(infeasible, 1.0, v_g), airspeed, wind_x, wind_y)
    return np.where(infeasible, np.nan, psi), infeasible


def heading_rates(psi: Any, phi: Any, airspeed: Any, wind_x: Any, wind_y: Any, xp: Any = np) -> tuple[Any, Any, Any]:
    """``(ẋ, ẏ, ψ̇)`` of the heading form: ground velocity v_a (cos ψ, sin ψ) + w and the coordinated turn ψ̇ = (g / v_a) tan φ.

    Parameters
    ----------
    psi
        Air-relative heading ψ, radians.
    phi
        The bank flown, radians.
    airspeed
        v_a in m/s.
    wind_x, wind_y
        The wind components in m/s.
    xp
        Array namespace whose ``cos``, ``sin`` and ``tan`` are used.

    Returns
    -------
    tuple
        ``(x_dot, y_dot, psi_dot)`` in m/s, m/s and rad/s.

    Examples
    --------
    >>> import math
    >>> x_dot, y_dot, psi_dot = heading_rates(0.0, math.radians(45.0), 10.0, -15.0, 0.0, xp=math)
    >>> x_dot, y_dot, round(psi_dot, 6)  # blown backwards at 5 m/s while turning at g / v_a
    (-5.0, 0.0, 0.980665)
    """
    return airspeed * xp.cos(psi) + wind_x, airspeed * xp.sin(psi) + wind_y, GRAVITY * xp.tan(phi) / airspeed


def bank_beyond_limit(phi_c: Any, bank_limit: Any, xp: Any = np) -> Any:
    """1.0 where the commanded bank ``phi_c`` is beyond ±``bank_limit`` (it is clipped), else 0.0: the heading form's saturation.

    Parameters
    ----------
    phi_c
        The commanded bank, radians.
    bank_limit
        φ_max in radians.
    xp
        Array namespace: ``numpy``, ``math`` or a symbolic one with ``fabs``/``sign``.

    Returns
    -------
    Any
        1.0 where clipped, else 0.0.

    Examples
    --------
    >>> import math
    >>> bank_beyond_limit(0.9, 0.5, xp=math), bank_beyond_limit(-0.2, 0.5, xp=math)
    (1.0, 0.0)
    """
    if xp in (np, math):
        return (abs(phi_c) > bank_limit) * 1.0
    return (1 + xp.sign(xp.fabs(phi_c) - bank_limit)) / 2


def kinematics(chi: Any, v_g: Any, xp: Any = np) -> tuple[Any, Any]:
    """(ẋ, ẏ) = v_g (cos chi, sin chi) (eq. (2)).

    Parameters
    ----------
    chi
        Course χ, radians.
    v_g
        Ground speed, m/s.
    xp
        Array namespace whose ``cos`` and ``sin`` are used.

    Returns
    -------
    tuple
        ``(x_dot, y_dot)``, the ground velocity in m/s.

    Examples
    --------
    >>> import math
    >>> x_dot, y_dot = kinematics(math.pi / 2, 12.0)
    >>> round(float(x_dot), 9), float(y_dot)
    (0.0, 12.0)
    """
    return v_g * xp.cos(chi), v_g * xp.sin(chi)


__all__ = [
    "GRAVITY",
    "MAX_AIRSPEED",
    "MAX_WIND_RATIO",
    "Model",
    "bank_beyond_limit",
    "bank_command",
    "bank_saturated",
    "bank_target",
    "course_rate",
    "crab_cosine",
    "ground_speed",
    "heading",
    "heading_course",
    "heading_rates",
    "kinematics",
    "roll_rate",
    "roll_rates",
    "start_heading",
    "start_headings",
]
