"""The inner loop that flies a bank command on a JSBSim airframe: four small loops, gains in one dataclass.

- **roll**: the bank command slew-limited (``roll_slew``, PX4's ``FW_PN_R_SLEW_MAX`` 90°/s), then PI on the bank
  error plus roll-rate damping → aileron; the integrator runs only within ``roll_i_zone`` of the command and
  not while the aileron is saturated the same way (anti-windup), so a long reversal at the bank limit does not
  wind it up into an overshoot past the limit;
- **yaw**: sideslip feedback plus yaw-rate damping (about the coordinated-turn rate g sin φ / V) → rudder;
- **pitch**: altitude (PI, with climb-rate damping) → pitch command, plus the level-turn feed-forward
  ``k_turn (1/cos φ − 1)``; the pitch error through a PI with pitch-rate damping → elevator;
- **speed**: PI on airspeed → throttle.

Every loop adds to the trimmed command, so the loop starts with no transient. Signs follow JSBSim:
aileron + rolls right, elevator + pitches nose down, rudder + yaws nose left. Angles are NED (roll
right wing down positive, pitch nose up positive); the conversion from the toolkit's signed bank is
:func:`acvf_design.sixdof.jsbsim_frame.roll_from_bank`. The defaults fly J3Cub, c172p and c172x with the
same gains at 50 Hz.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.sim.model import GRAVITY
from acvf_design.sixdof.trim import TrimState


@dataclass(frozen=True)
class InnerLoopGains:
    """Gains of the inner loop (commands are JSBSim's normalised ones; angles rad, rates rad/s, m, m/s).

    Attributes
    ----------
    roll_kp, roll_ki, roll_kd
        Aileron per rad of bank error, per rad·s of its integral, per rad/s of roll rate.
    roll_slew
        Largest rate of the bank command the roll loop follows, rad/s (0: not limited).
    roll_i_zone
        The bank error (rad) within which the roll integrator runs (0: everywhere).
    roll_i_leak
        Rate (1/s) at which the roll integrator decays while it does not run (outside ``roll_i_zone`` or with the
        aileron saturated toward the error): a turn's integral does not push the next turn past the limit.
    yaw_k_beta, yaw_k_r
        Rudder per rad of sideslip and per rad/s of yaw rate beyond the coordinated-turn rate.
    alt_kp, alt_ki, alt_kd
        Pitch command (rad) per metre of altitude error, per m·s of its integral, per m/s of climb rate.
    pitch_limit
        Limit on the pitch command's departure from the trim pitch, rad.
    turn_ff
        Level-turn pitch feed-forward: ``turn_ff · (1/cos φ − 1)`` rad added to the pitch command.
    pitch_kp, pitch_ki, pitch_kd
        Elevator per rad of pitch error, per rad·s of its integral, per rad/s of pitch rate.
    speed_kp, speed_ki
        Throttle per m/s of airspeed error and per m of its integral.

    Raises
    ------
    ParameterError
        For a gain that is negative or not finite.

    Examples
    --------
    >>> gains = InnerLoopGains(roll_kp=3.0)
    >>> gains.roll_kp, gains.to_dict()["speed_ki"]
    (3.0, 0.05)
    >>> InnerLoopGains(alt_kp=-1.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: inner-loop gain alt_kp must be finite and non-negative, got -1.0
    """

    roll_kp: float = 6.0
    roll_ki: float = 1.0
    roll_kd: float = 0.9
    roll_slew: float = math.radians(90.0)
    roll_i_zone: float = math.radians(5.0)
    roll_i_leak: float = 3.0
    yaw_k_beta: float = 2.0
    yaw_k_r: float = 1.0
    alt_kp: float = 0.02
    alt_ki: float = 0.002
    alt_kd: float = 0.04
    pitch_limit: float = 0.25
    turn_ff: float = 0.05
    pitch_kp: float = 2.0
    pitch_ki: float = 0.5
    pitch_kd: float = 0.4
    speed_kp: float = 0.2
    speed_ki: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"inner-loop gain {f.name} must be finite and non-negative, got {value!r}")

    def to_dict(self) -> dict[str, float]:
        """Plain JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> InnerLoopGains:
        """The default gains with those of ``values`` instead.

        Parameters
        ----------
        values
            Gain name to value; ``None`` or empty for the defaults.

        Returns
        -------
        InnerLoopGains
            The gains.

        Raises
        ------
        ParameterError
            For an unknown gain's name, or a negative or non-finite gain.

        Examples
        --------
        >>> InnerLoopGains.from_mapping({"roll_kp": 3.0}).roll_kp
        3.0
        """
        values = dict(values or {})
        known = {f.name for f in fields(cls)}
        unknown = set(values) - known
        if unknown:
            raise ParameterError(f"unknown inner-loop gain(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(known))}")
        return cls(**{k: float(v) for k, v in values.items()})


def _clip(value: float, low: float, high: float) -> float:
    return max(low, min(high, value))


@dataclass
class InnerLoop:
    """The inner loop's state (integrators) around one trim; call :meth:`command` every control step.

    Parameters
    ----------
    gains
        The loop gains.
    trim
        The trimmed state (commands the loop adds to; target altitude and airspeed).
    dt
        Control period, s.

    Examples
    --------
    >>> trim = TrimState(0.5, -0.1, 0.0, 0.0, 0.05, 0.05, 0.0, 25.0, 0.0, (0.0, 0.0), 300.0)
    >>> loop = InnerLoop(InnerLoopGains(), trim, dt=0.02)
    >>> level = {"phi": 0.0, "theta": 0.05, "p": 0.0, "q": 0.0, "r": 0.0, "beta": 0.0, "h": 300.0, "h_dot": 0.0, "airspeed": 25.0}
    >>> loop.command(level, 0.0)  # on the trim: the trimmed commands
    {'aileron': 0.0, 'elevator': -0.1, 'rudder': 0.0, 'throttle': 0.5}
    >>> loop.command(level, 0.1)["aileron"] > 0  # a roll to the right: aileron +
    True
    """

    gains: InnerLoopGains
    trim: TrimState
    dt: float

    def __post_init__(self) -> None:
        self.i_roll = 0.0
        self.roll_ref: float | None = None
        self.i_alt = 0.0
        self.i_pitch = 0.0
        self.i_speed = 0.0
        self.altitude_target = self.trim.altitude
        self.airspeed_target = self.trim.airspeed

    def command(self, s: dict[str, float], roll_c: float) -> dict[str, float]:
        """JSBSim's commands for the NED roll command ``roll_c``, one control step on.

        Parameters
        ----------
        s
            The measured state: ``phi, theta, p, q, r, beta`` (rad, rad/s), ``h`` (m), ``h_dot`` (m/s) and
            ``airspeed`` (m/s).
        roll_c
            The roll command, rad (NED: right wing down positive).

        Returns
        -------
        dict of str to float
            ``aileron``, ``elevator``, ``rudder`` in [-1, 1] and ``throttle`` in [0, 1].
        """
        g, t, dt = self.gains, self.trim, self.dt
        # roll: the command slew-limited, PI on the bank error (integrating near the command only), roll-rate damping
        ref = s["phi"] if self.roll_ref is None else self.roll_ref
        step = g.roll_slew * dt if g.roll_slew > 0 else math.inf
        self.roll_ref = ref + _clip(roll_c - ref, -step, step)
        e_phi = self.roll_ref - s["phi"]
        aileron = t.aileron + g.roll_kp * e_phi + g.roll_ki * self.i_roll - g.roll_kd * s["p"]
        pushing = abs(aileron) >= 1.0 and e_phi * aileron > 0  # saturated toward the error: integrating winds up
        if (g.roll_i_zone == 0 or abs(e_phi) < g.roll_i_zone) and not pushing:
            self.i_roll = _clip(self.i_roll + e_phi * dt, -0.5, 0.5)
        else:
            self.i_roll *= math.exp(-g.roll_i_leak * dt)
        # yaw: sideslip to zero (nose toward the relative wind: rudder −), yaw rate beyond the turn's
        r_turn = GRAVITY * math.sin(s["phi"]) / max(s["airspeed"], 1.0)
        rudder = t.rudder - g.yaw_k_beta * s["beta"] + g.yaw_k_r * (s["r"] - r_turn)
        # pitch: altitude → pitch command (with the level-turn feed-forward) → elevator (nose down +)
        e_h = self.altitude_target - s["h"]
        self.i_alt = _clip(self.i_alt + e_h * dt, -50.0, 50.0)
        cos_phi = max(math.cos(s["phi"]), 0.3)
        d_theta = g.alt_kp * e_h + g.alt_ki * self.i_alt - g.alt_kd * s["h_dot"] + g.turn_ff * (1.0 / cos_phi - 1.0)
        theta_c = t.theta + _clip(d_theta, -g.pitch_limit, g.pitch_limit)
        e_theta = theta_c - s["theta"]
        self.i_pitch = _clip(self.i_pitch + e_theta * dt, -0.5, 0.5)
        elevator = t.elevator - (g.pitch_kp * e_theta + g.pitch_ki * self.i_pitch - g.pitch_kd * s["q"])
        # speed: PI on airspeed → throttle
        e_v = self.airspeed_target - s["airspeed"]
        self.i_speed = _clip(self.i_speed + e_v * dt, -20.0, 20.0)
        throttle = t.throttle + g.speed_kp * e_v + g.speed_ki * self.i_speed
        return {
            "aileron": _clip(aileron, -1.0, 1.0),
            "elevator": _clip(elevator, -1.0, 1.0),
            "rudder": _clip(rudder, -1.0, 1.0),
            "throttle": _clip(throttle, 0.0, 1.0),
        }


__all__ = ["InnerLoop", "InnerLoopGains"]
