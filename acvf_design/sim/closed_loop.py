"""The closed loop as one symbolic :class:`~acvf_design.program.Program`: model (2)-(3) plus the law.

The compiled kernels are printed from this program. It is not typed again: the wind triangle, the
course model and the kinematics are the functions of :mod:`acvf_design.sim.model`, called here on SymPy
symbols through a small array namespace, and the law's steps are the derivation's own program.

Inputs are the state ``(x, y, chi)``; every per-case value (the law's gains, the wind
``model_w_x, model_w_y``, the airspeed ``model_v_a`` and, when the acceleration is limited,
``model_a_max``, and with a bank limit ``model_bank_limit``) is a parameter, so that one compiled kernel
serves any batch. Outputs: ``x_dot, y_dot, chi_dot, j_dot`` (``j_dot = a_u²``, the effort integrand) and
the terms the metrics need: ``e``, ``a_u``, ``phi`` (the bank of the turn flown, atan(v_g χ̇ / (g cos(χ − ψ))))
and ``bank_sat`` (1 where the commanded bank is beyond the limit).

With roll dynamics (:class:`RollForm`: the model's ``roll_tau > 0``) the bank is a state: the program takes
the inputs ``bank`` (φ, rad) and, with a delay, ``bank_delay`` (the Padé state d) after ``chi``, returns their
rates ``bank_dot`` and ``bank_delay_dot`` last (:func:`~acvf_design.sim.model.roll_rates`), and ``phi`` is
the bank state itself; ``model_roll_tau`` (and ``model_roll_rate_limit``, ``model_roll_delay``) are
per-case parameters after the others.

A *stateful* law (a parametric curve's, which carries its closest-point parameter from call to call)
takes one more input, ``w_prev``, and the closed loop one more output, ``w_star`` (:data:`STATE_OUTPUT`): the
kernel keeps ``w`` per case and carries it as :meth:`acvf_design.sim.loop.ClosedLoop.step` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.c_kernel import ROLL_STATES
from acvf_design.laws.derive import Derivation
from acvf_design.program import Param, Program
from acvf_design.sim.model import (
    bank_beyond_limit,
    bank_command,
    bank_course_rate,
    bank_saturated,
    bank_target,
    commanded_rate,
    course_rate,
    crab_cosine,
    ground_speed,
    heading_course,
    heading_rates,
    kinematics,
    roll_rates,
)

#: State outputs in RK4 order (the effort J is the fourth state).
RATE_OUTPUTS = ("x_dot", "y_dot", "chi_dot", "j_dot")
#: State outputs of the heading form (a wind at or above the airspeed): the heading's rate in place of the course's.
HEADING_RATE_OUTPUTS = ("x_dot", "y_dot", "psi_dot", "j_dot")
#: The heading form's third state, the air-relative heading ψ (rad).
PSI = sym.real("psi")
#: Terms the online metrics need.
METRIC_OUTPUTS = ("e", "a_u", "phi", "bank_sat")
#: Input and output of a stateful law's caller-owned state (the closest-point parameter of a parametric curve).
STATE_INPUT = "w_prev"
STATE_OUTPUT = "w_star"

# Model values as per-case parameters, named apart from any law parameter (NPFG's wind estimate is w_x, w_y).
WIND_X = Param("model_w_x", 0.0, "true wind component along +x, m/s", "model eq. (2)", "real")
WIND_Y = Param("model_w_y", 0.0, "true wind component along +y, m/s", "model eq. (2)", "real")
AIRSPEED = Param("model_v_a", 10.0, "airspeed v_a, m/s", "model eq. (2)")
A_MAX = Param("model_a_max", 1.0, "limit on |a_u|, m/s^2", "model (optional limit)")
BANK_LIMIT = Param("model_bank_limit", 0.7853981633974483, "bank limit phi_max of the coordinated turn, rad", "model (optional limit)")
ROLL_TAU = Param("model_roll_tau", 0.5, "roll time constant tau_phi of the bank lag, s", "model (roll dynamics)")
ROLL_RATE_LIMIT = Param("model_roll_rate_limit", 1.5707963267948966, "largest roll rate |phi_dot|, rad/s", "model (roll dynamics)")
ROLL_DELAY = Param("model_roll_delay", 0.1, "transport delay of the bank command (first-order Pade), s", "model (roll dynamics)")
MODEL_PARAMS = (WIND_X, WIND_Y, AIRSPEED)

#: Names the closed loop adds after the law's steps.
_ADDED = ("v_g", "cos_crab", "chi_dot", "x_dot", "y_dot", "a_u", "j_dot", "phi", "bank_sat", "bank_target", "bank_dot", "bank_delay_dot", "phi_c", "psi_dot")


@dataclass(frozen=True)
class RollForm:
    """Which roll dynamics a lagged closed-loop program has (the bank is a state whenever there is one).

    Attributes
    ----------
    rate_limited
        The roll rate is clipped to ``±model_roll_rate_limit``.
    delayed
        The bank command passes a first-order Padé delay (a second state, ``bank_delay``).

    Examples
    --------
    >>> from acvf_design.sim.model import Model
    >>> RollForm.of(Model(roll_tau=0.5, roll_delay=0.1))
    RollForm(rate_limited=False, delayed=True)
    >>> RollForm.of(Model()) is None
    True
    """

    rate_limited: bool = False
    delayed: bool = False

    @classmethod
    def of(cls, model: Any) -> RollForm | None:
        """The roll form of ``model`` (a :class:`~acvf_design.sim.model.Model`), ``None`` for an instantaneous bank.

        Parameters
        ----------
        model
            The vehicle model.

        Returns
        -------
        RollForm or None
            ``None`` where ``model.roll_tau == 0``.

        Examples
        --------
        >>> from acvf_design.sim.model import Model
        >>> RollForm.of(Model(roll_tau=0.3, roll_rate_limit=1.0))
        RollForm(rate_limited=True, delayed=False)
        """
        if not model.lagged:
            return None
        return cls(model.roll_rate_limit is not None, model.roll_delay > 0)

    @property
    def params(self) -> tuple[Param, ...]:
        """The per-case parameters of these dynamics, in kernel order."""
        return (ROLL_TAU,) + ((ROLL_RATE_LIMIT,) if self.rate_limited else ()) + ((ROLL_DELAY,) if self.delayed else ())

    @property
    def states(self) -> tuple[tuple[str, str], ...]:
        """``(input, rate output)`` of the bank states (:data:`ROLL_STATES`): the bank, and the delay's with a delay."""
        return ROLL_STATES[: 2 if self.delayed else 1]

    def describe(self) -> str:
        """A short description for a generated file's header, e.g. ``"lag tau_phi, rate limit, Pade delay"``.

        Returns
        -------
        str
            The parts these dynamics have.

        Examples
        --------
        >>> RollForm(rate_limited=True, delayed=True).describe()
        'lag tau_phi, rate limit, Pade delay'
        """
        return ", ".join(["lag tau_phi"] + (["rate limit"] if self.rate_limited else []) + (["Pade delay"] if self.delayed else []))

    def values(self, model: Any) -> dict[str, float]:
        """The parameter values of ``model``'s roll dynamics by kernel name.

        Parameters
        ----------
        model
            The vehicle model (of this form).

        Returns
        -------
        dict
            ``model_roll_tau`` and, as the form has them, ``model_roll_rate_limit``, ``model_roll_delay``.

        Examples
        --------
        >>> from acvf_design.sim.model import Model
        >>> RollForm.of(Model(roll_tau=0.5)).values(Model(roll_tau=0.5))
        {'model_roll_tau': 0.5}
        """
        out = {ROLL_TAU.name: float(model.roll_tau)}
        if self.rate_limited:
            out[ROLL_RATE_LIMIT.name] = float(model.roll_rate_limit)
        if self.delayed:
            out[ROLL_DELAY.name] = float(model.roll_delay)
        return out


class SymbolicNamespace:
    """The functions :mod:`acvf_design.sim.model` asks of its array namespace ``xp``, on SymPy expressions.

    Used as a namespace (the class itself, never an instance): ``cos``, ``sin``, ``sqrt``, ``tan``, ``atan``,
    ``atan2``, ``sign``, ``fabs`` (:class:`sympy.Abs`), ``fmin`` (:class:`sympy.Min`) and ``fmax`` (:class:`sympy.Max`).

    Examples
    --------
    >>> from acvf_design.sim.model import ground_speed
    >>> v_a, chi = sp.symbols("v_a chi", positive=True)
    >>> ground_speed(chi, v_a, 0, 0, SymbolicNamespace)
    v_a
    >>> SymbolicNamespace.fmin(chi, 1)
    Min(1, chi)
    """

    cos = staticmethod(sp.cos)
    sin = staticmethod(sp.sin)
    sqrt = staticmethod(sp.sqrt)
    tan = staticmethod(sp.tan)
    atan = staticmethod(sp.atan)
    atan2 = staticmethod(sp.atan2)
    sign = staticmethod(sp.sign)
    fabs = staticmethod(sp.Abs)
    fmin = staticmethod(sp.Min)
    fmax = staticmethod(sp.Max)


@dataclass(frozen=True)
class ClosedLoopProgram:
    """A closed-loop program and how its parameters map onto a law and a model.

    Attributes
    ----------
    program
        Inputs ``x, y, chi``; parameters: the law's, then ``model_w_x, model_w_y, model_v_a`` (and ``model_a_max``).
    law_params
        Names of the law's parameters, in order.
    limited
        Whether the lateral acceleration is clipped (``a_max`` is then a parameter after the wind and airspeed).
    bank_limited
        Whether the bank is limited (``model_bank_limit`` is then the last parameter).
    stateful
        Whether the law carries a caller-owned state: the program then takes ``w_prev`` after ``chi`` and
        returns ``w_star`` after the metric outputs.
    roll
        The roll dynamics (:class:`RollForm`), ``None`` for an instantaneous bank.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> loop = closed_loop_program(resolve("10*sin(0.05*x)", "proposed"))
    >>> loop.law_params, loop.limited, loop.bank_limited, loop.stateful
    (('k', 'eta', 'eps', 'alpha'), False, False, False)
    """

    program: Program
    law_params: tuple[str, ...]
    limited: bool
    bank_limited: bool = False
    stateful: bool = False
    roll: RollForm | None = None


class Unsupported(ValueError):
    """A program the compiled kernels cannot run (the NumPy path runs it).

    A :class:`ValueError`, raised by :func:`check_supported` and :func:`closed_loop_program`.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> try:
    ...     check_supported(resolve("parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]", "proposed"))
    ... except Unsupported as error:
    ...     print("refused:", isinstance(error, ValueError))
    refused: True
    """


def is_stateful(derivation: Derivation) -> bool:
    """Whether ``derivation``'s program takes the caller-owned state ``w_prev`` (a parametric curve's)."""
    return STATE_INPUT in {s.name for s in derivation.program.inputs}


def check_supported(derivation: Derivation, allow_state: bool = False) -> None:
    """Raise :class:`Unsupported` unless the law's program is a function of ``(x, y, chi, v_g)`` with ``chi_c`` and ``alpha``.

    With ``allow_state`` a stateful program is accepted too: inputs ``(x, y, chi, v_g, w_prev)`` and an output
    ``w_star`` (the C batch kernel carries it; callers that evaluate the program on recorded states must pass
    the carried ``w`` themselves, so the default refuses it).

    Parameters
    ----------
    derivation
        The derived law on its path.
    allow_state
        Accept a stateful program (inputs ``(x, y, chi, v_g, w_prev)``, output ``w_star``).

    Raises
    ------
    Unsupported
        For other inputs, a ``w_prev`` without ``w_star``, no ``chi_c`` output or ``alpha`` parameter, or a
        law parameter named like a model parameter of the kernels (``model_w_x``, ...).

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> eight = resolve("parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]", "proposed")
    >>> check_supported(eight, allow_state=True)  # accepted: returns None
    >>> check_supported(eight)
    Traceback (most recent call last):
    ...
    acvf_design.sim.closed_loop.Unsupported: law 'proposed' on 'parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]' takes inputs ('x', 'y', 'chi', 'v_g', 'w_prev'), not (x, y, chi, v_g)
    """
    program = derivation.program
    names = tuple(s.name for s in program.inputs)
    state = tuple(s.name for s in sym.STATE_INPUTS)
    if names not in ((state, state + (STATE_INPUT,)) if allow_state else (state,)):
        wanted = "(x, y, chi, v_g[, w_prev])" if allow_state else "(x, y, chi, v_g)"
        raise Unsupported(f"law {derivation.law.name!r} on '{derivation.spec.text}' takes inputs {names}, not {wanted}")
    if names[-1] == STATE_INPUT and STATE_OUTPUT not in program.outputs:
        raise Unsupported(f"law {derivation.law.name!r} takes w_prev but returns no w_star")
    if "chi_c" not in program.outputs or "alpha" not in program.param_names:
        raise Unsupported(f"law {derivation.law.name!r} has no chi_c output or no course-model constant alpha")
    clash = {p.name for p in MODEL_PARAMS + (A_MAX, BANK_LIMIT, ROLL_TAU, ROLL_RATE_LIMIT, ROLL_DELAY)} & set(program.param_names)
    if clash:
        raise Unsupported(f"law {derivation.law.name!r} has parameters {sorted(clash)}, names the kernels reserve")


def closed_loop_program(
    derivation: Derivation,
    limited: bool = False,
    bank_limited: bool = False,
    allow_state: bool = False,
    roll: RollForm | None = None,
    heading: bool = False,
) -> ClosedLoopProgram:
    """The closed loop of ``derivation``'s law in the model of :mod:`acvf_design.sim.model`.

    A stateful law's program adds the input ``w_prev`` and the output ``w_star`` (its own step).

    Parameters
    ----------
    derivation
        The derived law on its path; its program is used step for step.
    limited
        Clip the course rate to ``±a_max/v_g`` (``a_max`` becomes a parameter).
    bank_limited
        Fly the command as a coordinated turn with |φ| <= φ_max (:func:`~acvf_design.sim.model.course_rate`;
        ``model_bank_limit`` becomes a parameter).
    allow_state
        Accept a stateful law (:func:`check_supported`); only a kernel that carries ``w`` may ask for it.
    roll
        Roll dynamics (the bank a state, :class:`RollForm`), or ``None`` for an instantaneous bank.
    heading
        The heading form (a wind at or above the airspeed): the third input is the heading ``psi`` and the
        third output its rate ``psi_dot`` (:meth:`~acvf_design.sim.loop.ClosedLoop.heading_rhs`); needs ``bank_limited``.

    Returns
    -------
    ClosedLoopProgram
        The program (outputs ``x_dot, y_dot, chi_dot, j_dot, e, a_u, phi, bank_sat`` [, ``w_star``]
        [, ``bank_dot`` [, ``bank_delay_dot``]]) and its parameter layout.

    Raises
    ------
    Unsupported
        Where :func:`check_supported` refuses the law, or the law assigns a name the closed loop needs.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> loop = closed_loop_program(resolve("10*sin(0.05*x)", "proposed"), bank_limited=True)
    >>> loop.program.outputs
    ('x_dot', 'y_dot', 'chi_dot', 'j_dot', 'e', 'a_u', 'phi', 'bank_sat')
    >>> [p.name for p in loop.program.params]
    ['k', 'eta', 'eps', 'alpha', 'model_w_x', 'model_w_y', 'model_v_a', 'model_bank_limit']
    >>> lagged = closed_loop_program(resolve("10*sin(0.05*x)", "proposed"), roll=RollForm(delayed=True))
    >>> [s.name for s in lagged.program.inputs], lagged.program.outputs[-2:]
    (['x', 'y', 'chi', 'bank', 'bank_delay'], ('bank_dot', 'bank_delay_dot'))
    """
    guidance = derivation.program
    check_supported(derivation, allow_state)
    clash = set(_ADDED[1:]) & {s.name for s, _ in guidance.steps}
    if clash:
        raise Unsupported(f"law {derivation.law.name!r} assigns {sorted(clash)}, names the closed loop needs")
    xp = SymbolicNamespace
    alpha = next(p.symbol for p in guidance.params if p.name == "alpha")
    chi_c = next(s for s, _ in guidance.steps if s.name == "chi_c")
    # a law that commands a bank: its a_cmd is flown as the coordinated turn atan(a_cmd / g) (sim.model.commanded_rate)
    a_cmd = next((s for s, _ in guidance.steps if s.name == "a_cmd"), None) if "a_cmd" in guidance.outputs else None
    model_params = MODEL_PARAMS + ((A_MAX,) if limited else ()) + ((BANK_LIMIT,) if bank_limited else ()) + (roll.params if roll else ())
    w_x, w_y, v_a = WIND_X.symbol, WIND_Y.symbol, AIRSPEED.symbol
    bank_limit = BANK_LIMIT.symbol if bank_limited else None
    chi_dot, a_u, cos_crab = sym.real("chi_dot"), sym.real("a_u"), sym.real("cos_crab")
    bank_states = tuple(sym.real(name) for name, _ in roll.states) if roll else ()
    if heading:
        if not bank_limited or limited:
            raise Unsupported("the heading form flies a bank limit and no a_max")
        steps = _heading_steps(guidance, chi_c, alpha, a_cmd, bank_states, cos_crab, chi_dot, a_u)
    else:
        x_dot_expr, y_dot_expr = kinematics(sym.chi, sym.v_g, xp)
        rate = course_rate(
            sym.chi,
            chi_c,
            alpha,
            sym.v_g,
            A_MAX.symbol if limited else None,
            xp,
            bank_limit=bank_limit,
            cos_crab=cos_crab,
            phi=bank_states[0] if roll else None,
            a_cmd=a_cmd,
        )
        steps = (
            ((sym.v_g, ground_speed(sym.chi, v_a, w_x, w_y, xp)),)
            + guidance.steps
            + (
                (cos_crab, crab_cosine(sym.chi, v_a, w_x, w_y, xp)),
                (chi_dot, rate),
                (sym.real("x_dot"), x_dot_expr),
                (sym.real("y_dot"), y_dot_expr),
                (a_u, sym.v_g * chi_dot),
                (sym.real("j_dot"), a_u * a_u),
                (sym.real("phi"), bank_states[0] if roll else bank_command(chi_dot, sym.v_g, cos_crab, xp)),
                (sym.real("bank_sat"), bank_saturated(sym.chi, chi_c, alpha, sym.v_g, cos_crab, bank_limit, xp, a_cmd)),
            )
        )
    rate_outputs: tuple[str, ...] = ()
    if roll:
        target = sym.real("bank_target")
        phi_dot, delay_dot = roll_rates(
            bank_states[0],
            bank_states[1] if roll.delayed else 0,
            target,
            ROLL_TAU.symbol,
            ROLL_RATE_LIMIT.symbol if roll.rate_limited else None,
            ROLL_DELAY.symbol if roll.delayed else 0,
            bank_limit,
            xp,
        )
        if not heading:  # the heading form has its target already
            steps += ((target, bank_target(sym.chi, chi_c, alpha, sym.v_g, cos_crab, bank_limit, xp, a_cmd)),)
        steps += ((sym.real("bank_dot"), phi_dot),)
        if roll.delayed:
            steps += ((sym.real("bank_delay_dot"), delay_dot),)
        rate_outputs = tuple(rate_name for _, rate_name in roll.states)
    stateful = is_stateful(derivation)
    w_prev = next(s for s in guidance.inputs if s.name == STATE_INPUT) if stateful else None
    angle = PSI if heading else sym.chi
    program = Program(
        name="acvf_closed_loop",
        inputs=(sym.x, sym.y, angle) + ((w_prev,) if stateful else ()) + bank_states,
        params=guidance.params + model_params,
        steps=steps,
        outputs=(HEADING_RATE_OUTPUTS if heading else RATE_OUTPUTS) + METRIC_OUTPUTS + ((STATE_OUTPUT,) if stateful else ()) + rate_outputs,
        header=guidance.header
        + (
            "closed loop: model eqs. (2)-(3)"
            + (" in the heading form (state psi)" if heading else "")
            + (" with |a_u| <= a_max" if limited else "")
            + (" with |phi| <= phi_max" if bank_limited else "")
            + (f" with roll dynamics ({roll.describe()})" if roll else ""),
        ),
    )
    return ClosedLoopProgram(program, guidance.param_names, limited, bank_limited, stateful, roll)


def _heading_steps(
    guidance: Program,
    chi_c: sp.Symbol,
    alpha: sp.Symbol,
    a_cmd: sp.Symbol | None,
    bank_states: tuple[sp.Symbol, ...],
    cos_crab: sp.Symbol,
    chi_dot: sp.Symbol,
    a_u: sp.Symbol,
) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
    """The steps of the heading form, as :meth:`~acvf_design.sim.loop.ClosedLoop.heading_rhs` takes them."""
    xp = SymbolicNamespace
    w_x, w_y, v_a, limit = WIND_X.symbol, WIND_Y.symbol, AIRSPEED.symbol, BANK_LIMIT.symbol
    chi_expr, v_g_expr, cos_expr = heading_course(PSI, v_a, w_x, w_y, xp)
    phi_c, phi = sym.real("phi_c"), sym.real("phi")
    target = sym.real("bank_target")
    bank = bank_states[0] if bank_states else target
    x_dot, y_dot, psi_dot = heading_rates(PSI, phi, v_a, w_x, w_y, xp)
    return (
        (sym.chi, chi_expr),
        (sym.v_g, v_g_expr),
        (cos_crab, cos_expr),
        *guidance.steps,
        (phi_c, bank_command(commanded_rate(sym.chi, chi_c, alpha, sym.v_g, cos_crab, a_cmd), sym.v_g, cos_crab, xp)),
        (target, xp.fmin(xp.fmax(phi_c, -limit), limit)),
        (phi, bank),
        (chi_dot, bank_course_rate(phi, sym.v_g, cos_crab, xp)),
        (sym.real("psi_dot"), psi_dot),
        (sym.real("x_dot"), x_dot),
        (sym.real("y_dot"), y_dot),
        (a_u, sym.v_g * chi_dot),
        (sym.real("j_dot"), a_u * a_u),
        (sym.real("bank_sat"), bank_beyond_limit(phi_c, limit, xp)),
    )


__all__ = [
    "AIRSPEED",
    "A_MAX",
    "BANK_LIMIT",
    "MODEL_PARAMS",
    "ROLL_DELAY",
    "ROLL_RATE_LIMIT",
    "ROLL_TAU",
    "WIND_X",
    "WIND_Y",
    "ClosedLoopProgram",
    "RollForm",
    "SymbolicNamespace",
    "Unsupported",
    "check_supported",
    "closed_loop_program",
]
