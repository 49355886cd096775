"""The closed loop on arrays of samples: the derivation's analysis program with the ground speed from the wind triangle.

The closed loop is never re-typed: every quantity comes from the analysis
:class:`~acvf_design.program.Program` of :func:`acvf_design.laws.derive.derive` (outputs ``e``,
``chi_tilde``, ``e_dot``, ``chi_tilde_dot``, ``e_dot_manifold``, ``v1dot_manifold``, ``v2dot``, ``vdot``
and, on curves, ``guard``, ``e2dot_manifold``, ``w_star`` ...).

- :class:`PathEvaluator` places samples of (x, e, chi) of an explicit path at ``y = f(x) - e`` and adds
  V̇₁ on the manifold χ = χ_d at the same (x, e);
- :class:`CurveEvaluator` takes samples of (x, y, chi) of a curve (and the projection state of a
  parametric curve).

**The realised course rate.** The analysis program has the law's commanded rate α(χ_c − χ). Where the
model limits the turn (``Model.a_max``, ``Model.bank_limit``) the vehicle flies
:func:`acvf_design.sim.model.course_rate` instead — the one realisation the simulators and the Monte
Carlo runs use — so :func:`rate_correction` adds the difference to dχ̃/dt, V̇₂ and V̇
(:meth:`PathEvaluator.__call__`, and the symbolic and CasADi forms of the composite V̇). A roll lag
(``Model.roll_tau > 0``) adds a bank state the verified state (x, e, χ) does not have: these evaluators
refuse it (:func:`require_static_model`) and are given the model without it (:func:`without_lag`), while
:class:`LaggedPathEvaluator` evaluates the lagged closed loop on samples of (x, e, χ, φ).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model, course_rate, crab_cosine, ground_speed


def require_static_model(model: Model) -> None:
    """Refuse a model with a roll lag: its bank is a state, and the verified state (x, e, χ) has none.

    Parameters
    ----------
    model
        The vehicle model to verify with.

    Raises
    ------
    ParameterError
        When ``model.roll_tau > 0``.

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import require_static_model
    >>> from acvf_design.sim.model import Model
    >>> require_static_model(Model())
    >>> require_static_model(Model(roll_tau=0.5))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: verify needs roll_tau = 0 (got 0.5 s): a roll lag adds a bank state the verified state (x, e, chi) does not have
    """
    if model.roll_tau > 0:
        raise ParameterError(
            f"verify needs roll_tau = 0 (got {model.roll_tau:g} s): a roll lag adds a bank state the verified state (x, e, chi) does not have"
        )


def without_lag(model: Model) -> Model:
    """The model with its roll dynamics removed (τ = 0, no rate limit or delay): the one the (x, e, χ) proofs are about.

    Parameters
    ----------
    model
        The vehicle model.

    Returns
    -------
    Model
        The same airspeed, wind and turn limits with the course rate realised at once (``model`` itself without a lag).

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import without_lag
    >>> from acvf_design.sim.model import Model
    >>> without_lag(Model(roll_tau=0.5)) == Model()
    True
    """
    return model.without_lag()


def lag_model_dict(model: Model) -> dict[str, float | None]:
    """The roll dynamics and bank limit a lag section is about, JSON-ready (degrees, seconds).

    Parameters
    ----------
    model
        The lagged vehicle model.

    Returns
    -------
    dict
        ``time_constant_s``, ``rate_limit_deg_s`` and ``bank_limit_deg`` (``None`` where there is none), ``delay_s``.

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import lag_model_dict
    >>> lag_model_dict(Model(roll_tau=0.5))
    {'time_constant_s': 0.5, 'rate_limit_deg_s': None, 'delay_s': 0.0, 'bank_limit_deg': None}
    """
    return {
        "time_constant_s": model.roll_tau,
        "rate_limit_deg_s": None if model.roll_rate_limit is None else math.degrees(model.roll_rate_limit),
        "delay_s": model.roll_delay,
        "bank_limit_deg": None if model.bank_limit is None else math.degrees(model.bank_limit),
    }


def turn_limited(model: Model) -> bool:
    """True when the model limits the course rate (``a_max`` or ``bank_limit``).

    Parameters
    ----------
    model
        The vehicle model.

    Returns
    -------
    bool
        Whether ``a_max`` or ``bank_limit`` is set.

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import turn_limited
    >>> from acvf_design.sim.model import Model
    >>> turn_limited(Model()), turn_limited(Model(a_max=5.0))
    (False, True)
    """
    return model.a_max is not None or model.bank_limit is not None


def rate_correction(model: Model, chi: Any, chi_c: Any, alpha: Any, v_g: Any, xp: Any = np) -> Any:
    """The realised course rate minus the commanded one, :func:`~acvf_design.sim.model.course_rate` − α(χ_c − χ) (rad/s).

    Zero where the model's limits are not reached.

    Parameters
    ----------
    model
        Airspeed, wind and turn limits (``a_max``, ``bank_limit``).
    chi
        Course (rad).
    chi_c
        The law's commanded course (rad).
    alpha
        The law's course-rate gain α (1/s).
    v_g
        Ground speed (m/s).
    xp
        The namespace of the operations: NumPy, CasADi or a SymPy namespace
        (:class:`~acvf_design.sim.closed_loop.SymbolicNamespace`).

    Returns
    -------
    float, numpy.ndarray or expression
        The correction to dχ̃/dt (rad/s), in the type of the inputs.

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import rate_correction
    >>> from acvf_design.sim.model import Model
    >>> float(rate_correction(Model(), 0.0, 1.0, 1.0, 10.0))  # no limit: no correction
    0.0
    >>> round(float(rate_correction(Model(a_max=1.0), 0.0, 1.0, 1.0, 10.0)), 6)  # 1 rad/s asked, a_max/v_g = 0.1 flown
    -0.9
    """
    wind_x, wind_y = model.wind
    cos_crab = crab_cosine(chi, model.airspeed, wind_x, wind_y, xp) if model.bank_limit is not None else None
    realised = course_rate(chi, chi_c, alpha, v_g, model.a_max, xp, bank_limit=model.bank_limit, cos_crab=cos_crab)
    return realised - alpha * (chi_c - chi)


class PathEvaluator:
    """Evaluates the analysis program of an explicit path on arrays of (x, e, chi) with the model's ground speed.

    Calling it (:meth:`__call__`) gives every program output at the samples; :meth:`point` does so at one point.

    Parameters
    ----------
    derivation
        A law derived on an explicit path y = f(x).
    params
        The resolved law parameters, with ``mu``.
    model
        Airspeed, wind and turn limits; a roll lag is refused.
    backend
        ``"numpy"`` (the generated NumPy code), ``"compiled"`` (the compiled array kernels) or ``"auto"``
        (:func:`~acvf_design.codegen.load.load_program`).
    samples
        About how many samples will be evaluated (lets ``"auto"`` choose), or None.

    Raises
    ------
    ParameterError
        For a model with ``roll_tau > 0``.

    Examples
    --------
    >>> from acvf_design.analysis.verify.evaluate import PathEvaluator
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> evaluator = PathEvaluator(derivation, derivation.analysis.resolve({}), Model())
    >>> point = evaluator.point(0.0, 5.0, 0.0)  # x = 0, e = 5 m (y = -5 m), flying east
    >>> point["y"], round(point["v_g"], 4), point["vdot"] > 0 > point["v1dot_manifold"]
    (-5.0, 14.0126, True)
    """

    def __init__(
        self, derivation: Derivation, params: Mapping[str, float], model: Model, backend: str = "numpy", samples: int | None = None
    ) -> None:
        self.derivation = derivation
        self.spec = derivation.spec
        self.params = dict(params)
        self.model = model
        self.wind_x, self.wind_y = model.wind
        analysis = derivation.analysis
        # compiled array kernels of the same programs where backend allows (acvf_design.codegen.load), else NumPy
        self.analysis = load_program(analysis, backend, samples=samples)
        manifold = analysis.subset(("e", "e_dot_manifold", "v1dot_manifold"), name="acvf_manifold")
        self.manifold = load_program(manifold, backend, samples=samples)
        require_static_model(model)
        self.limited = turn_limited(model)
        if self.limited:
            self.command = load_program(derivation.program.subset(("chi_c",), name="acvf_command"), backend, samples=samples)
            self.command_params = {k: v for k, v in self.params.items() if k in derivation.program.param_names}

    def ground_speed(self, chi: np.ndarray) -> np.ndarray:
        """Ground speed (m/s) flying course ``chi`` (rad) in the model's wind."""
        return ground_speed(chi, self.model.airspeed, self.wind_x, self.wind_y)

    def __call__(self, x: np.ndarray, e: np.ndarray, chi: np.ndarray) -> dict[str, np.ndarray]:
        """Every program output at the samples, with ``x``, ``y``, ``chi``, ``chi_d``, ``v_g`` and V̇₁ on χ = χ_d.

        Raises
        ------
        PathDomainError
            Where V̇, V̇₁ or V̇₂ is not finite (naming the first such sample).
        """
        f = self.spec.evaluate(x)["f"]
        y = f - e
        v_g = self.ground_speed(chi)
        out = {key: np.asarray(val, dtype=float) for key, val in self.analysis(x, y, chi, v_g, **self.params).items()}
        if self.limited:
            chi_c = np.broadcast_to(np.asarray(self.command(x, y, chi, v_g, **self.command_params)["chi_c"], dtype=float), x.shape)
            delta = rate_correction(self.model, chi, chi_c, self.params["alpha"], v_g)
            out["chi_tilde_dot"] = out["chi_tilde_dot"] + delta
            out["v2dot"] = out["v2dot"] + out["chi_tilde"] * delta
            out["vdot"] = out["vdot"] + self.params["mu"] * out["chi_tilde"] * delta
        chi_d = chi - out["chi_tilde"]
        on_s = self.manifold(x, y, chi_d, self.ground_speed(chi_d), **self.params)
        out["v1dot_manifold"] = np.broadcast_to(np.asarray(on_s["v1dot_manifold"], dtype=float), x.shape)
        out.update(x=x, y=y, chi=chi, chi_d=chi_d, v_g=v_g)
        bad = ~(np.isfinite(out["vdot"]) & np.isfinite(out["v1dot_manifold"]) & np.isfinite(out["v2dot"]))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise PathDomainError(
                f"the closed loop of {self.derivation.law.name!r} on '{self.spec.text}' is not finite at "
                f"x = {x[i]:g}, e = {e[i]:g}, chi = {math.degrees(chi[i]):g} deg"
            )
        return out

    def point(self, x: float, e: float, chi: float) -> dict[str, float]:
        """:meth:`__call__` at one point, as floats."""
        out = self(np.array([x], dtype=float), np.array([e], dtype=float), np.array([chi], dtype=float))
        return {key: float(np.ravel(val)[0]) for key, val in out.items()}


class LaggedPathEvaluator:
    """The closed loop of a roll-lagged model on arrays of (x, e, chi, phi) of an explicit path (the bank φ a state).

    Evaluates :func:`~acvf_design.analysis.sampling.lagged_sampling_program`: the analysis outputs with
    χ̃'s rate, V̇₂ and V̇ taken along the course rate of the bank, (g/v_g) tan φ cos(χ − ψ), and
    ``rate_correction``, that rate minus the commanded α(χ_c − χ) (the residual of (18)).

    Parameters
    ----------
    derivation
        A law derived on an explicit path y = f(x).
    params
        The resolved law parameters, with ``mu``.
    model
        Airspeed and wind (a bank limit bounds only the sampled φ); ``a_max`` is refused.
    backend
        ``"numpy"``, ``"compiled"`` or ``"auto"`` (:func:`~acvf_design.codegen.load.load_program`).
    samples
        About how many samples will be evaluated (lets ``"auto"`` choose), or None.

    Raises
    ------
    ParameterError
        For a model with ``a_max`` (the lagged course rate clipped by it is not sampled).
    PathDomainError
        When called on samples where the lagged closed loop is not finite.

    Examples
    --------
    >>> import math
    >>> from acvf_design.analysis.verify.evaluate import LaggedPathEvaluator, PathEvaluator
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> params = derivation.analysis.resolve({})
    >>> lagged = LaggedPathEvaluator(derivation, params, Model(roll_tau=0.5)).point(0.0, 5.0, 0.0, 0.0)
    >>> free = PathEvaluator(derivation, params, Model()).point(0.0, 5.0, 0.0)
    >>> lagged["e_dot"] == free["e_dot"], lagged["chi_tilde_dot"] == free["chi_tilde_dot"] + lagged["rate_correction"]
    (True, True)
    """

    def __init__(
        self, derivation: Derivation, params: Mapping[str, float], model: Model, backend: str = "numpy", samples: int | None = None
    ) -> None:
        from acvf_design.analysis.sampling import lagged_sampling_program
        from acvf_design.sim.closed_loop import AIRSPEED, WIND_X, WIND_Y

        if model.a_max is not None:
            raise ParameterError(
                "verify samples a roll-lagged model without a_max (the course rate of its bank is not clipped): drop --a-max"
            )
        self.derivation = derivation
        self.spec = derivation.spec
        self.model = model
        self.program = lagged_sampling_program(derivation)
        self.function = load_program(self.program, backend, samples=samples)
        wind_x, wind_y = model.wind
        values = {**params, WIND_X.name: wind_x, WIND_Y.name: wind_y, AIRSPEED.name: model.airspeed}
        self.values = {name: float(values[name]) for name in self.program.param_names}

    def __call__(self, x: np.ndarray, e: np.ndarray, chi: np.ndarray, phi: np.ndarray) -> dict[str, np.ndarray]:
        """Every output at the samples, with ``x``, ``y``, ``chi``, ``phi`` and ``v_g``.

        Raises
        ------
        PathDomainError
            Where V̇ or χ̃'s rate is not finite (naming the first such sample).
        """
        with np.errstate(all="ignore"):
            raw = self.function(x, e, chi, phi, **self.values)
        out = {key: np.broadcast_to(np.asarray(value, dtype=float), x.shape) for key, value in raw.items()}
        bad = ~(np.isfinite(out["vdot"]) & np.isfinite(out["chi_tilde_dot"]))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise PathDomainError(
                f"the lagged closed loop of {self.derivation.law.name!r} on '{self.spec.text}' is not finite at "
                f"x = {x[i]:g}, e = {e[i]:g}, chi = {math.degrees(chi[i]):g} deg, phi = {math.degrees(phi[i]):g} deg"
            )
        wind_x, wind_y = self.model.wind
        out.update(x=x, y=self.spec.evaluate(x)["f"] - e, chi=chi, phi=phi, v_g=ground_speed(chi, self.model.airspeed, wind_x, wind_y))
        return out

    def point(self, x: float, e: float, chi: float, phi: float) -> dict[str, float]:
        """:meth:`__call__` at one point, as floats."""
        out = self(*(np.array([v], dtype=float) for v in (x, e, chi, phi)))
        return {key: float(np.ravel(val)[0]) for key, val in out.items()}


def point_dict(ev: Mapping[str, float]) -> dict[str, float]:
    """JSON-ready description of one evaluated point of an explicit path: where it is and its errors (angles also in degrees).

    Parameters
    ----------
    ev
        One evaluated point with ``x``, ``y`` (m), ``chi`` (rad), ``e`` (m) and ``chi_tilde`` (rad), e.g.
        :meth:`PathEvaluator.point`; other keys are left out.

    Returns
    -------
    dict
        ``x``, ``y``, ``chi``, ``chi_deg``, ``e``, ``chi_tilde`` and ``chi_tilde_deg``.

    Examples
    --------
    >>> import math
    >>> from acvf_design.analysis.verify.evaluate import point_dict
    >>> d = point_dict({"x": 1.0, "y": -2.0, "chi": math.pi / 2, "e": 2.0, "chi_tilde": -math.pi / 4, "vdot": 3.0})
    >>> d["chi_deg"], d["chi_tilde_deg"], "vdot" in d
    (90.0, -45.0, False)
    """
    return {
        "x": ev["x"],
        "y": ev["y"],
        "chi": ev["chi"],
        "chi_deg": math.degrees(ev["chi"]),
        "e": ev["e"],
        "chi_tilde": ev["chi_tilde"],
        "chi_tilde_deg": math.degrees(ev["chi_tilde"]),
    }


class CurveEvaluator:
    """The analysis program of a curve on arrays of (x, y, chi), with the ground speed from the wind triangle.

    Calling it (:meth:`__call__`) gives every program output at the samples; :meth:`projection` gives
    the projection state of a parametric curve's samples.

    Parameters
    ----------
    derivation
        A law derived on an implicit or parametric curve.
    params
        The resolved law parameters, with ``mu``.
    model
        Airspeed, wind and turn limits; a roll lag is refused.

    Raises
    ------
    ParameterError
        For a model with ``roll_tau > 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.evaluate import CurveEvaluator
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("implicit: x**2 + y**2 - 2500")
    >>> evaluator = CurveEvaluator(derivation, derivation.analysis.resolve({}), Model())
    >>> out = evaluator(np.array([60.0]), np.array([0.0]), np.array([0.0]))
    >>> out["e"].round(4).tolist(), evaluator.projection(np.array([60.0]), np.array([0.0]))  # e = phi/|grad phi|
    ([9.1667], None)
    """

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model) -> None:
        self.derivation = derivation
        self.spec = derivation.spec
        self.params = dict(params)
        self.model = model
        self.analysis = load_program(derivation.analysis)
        self.parametric = self.spec.has_projection_state
        require_static_model(model)
        self.limited = turn_limited(model)
        if self.limited:
            self.command = load_program(derivation.program.subset(("chi_c",), name="acvf_command"))
            self.command_params = {k: v for k, v in self.params.items() if k in derivation.program.param_names}

    def ground_speed(self, chi: np.ndarray) -> np.ndarray:
        """Ground speed (m/s) flying course ``chi`` (rad) in the model's wind."""
        wx, wy = self.model.wind
        return ground_speed(chi, self.model.airspeed, wx, wy)

    def __call__(self, x: np.ndarray, y: np.ndarray, chi: np.ndarray, w: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every program output at the samples (``w``: the projection state of a parametric curve)."""
        state = (w,) if self.parametric else ()
        with np.errstate(all="ignore"):
            v_g = self.ground_speed(chi)
            out = self.analysis(x, y, chi, v_g, *state, **self.params)
            out = {key: np.broadcast_to(np.asarray(value, dtype=float), x.shape) for key, value in out.items()}
            if self.limited:
                chi_c = np.broadcast_to(
                    np.asarray(self.command(x, y, chi, v_g, *state, **self.command_params)["chi_c"], dtype=float), x.shape
                )
                delta = rate_correction(self.model, chi, chi_c, self.params["alpha"], v_g)
                out["chi_tilde_dot"] = out["chi_tilde_dot"] + delta
                out["v2dot"] = out["v2dot"] + out["chi_tilde"] * delta
                out["vdot"] = out["vdot"] + self.params["mu"] * out["chi_tilde"] * delta
        return out

    def projection(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        """The true closest parameter of each point (parametric curves), None for implicit curves."""
        if not self.parametric:
            return None
        from acvf_design.geometry.parametric import project_points

        return project_points(self.spec, x, y)


__all__ = [
    "CurveEvaluator",
    "LaggedPathEvaluator",
    "PathEvaluator",
    "point_dict",
    "rate_correction",
    "lag_model_dict",
    "require_static_model",
    "turn_limited",
    "without_lag",
]
