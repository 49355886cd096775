"""The closed loop on arrays of samples: the derivation's analysis program with the ground speed from the wind triangle.

The closed loop is never re-typed: every quantity comes from the analysis
:class:`~acvf_design.program.Program` of :func:`acvf_design.laws.derive.derive` (outputs ``e``,
``chi_tilde``, ``e_dot``, ``chi_tilde_dot``, ``e_dot_manifold``, ``v1dot_manifold``, ``v2dot``, ``vdot``
and, on curves, ``guard``, ``e2dot_manifold``, ``w_star`` ...).

- :class:`PathEvaluator` places samples of (x, e, chi) of an explicit path at ``y = f(x) - e`` and adds
  V̇₁ on the manifold χ = χ_d at the same (x, e);
- :class:`CurveEvaluator` takes samples of (x, y, chi) of a curve (and the projection state of a
  parametric curve).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from acvf_design.codegen.load import load_program
from acvf_design.errors import PathDomainError
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model, ground_speed


class PathEvaluator:
    """Evaluates the analysis program of an explicit path on arrays of (x, e, chi) with the model's ground speed."""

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


def point_dict(ev: Mapping[str, float]) -> dict[str, float]:
    """JSON-ready description of one evaluated point of an explicit path: where it is and its errors (angles also in degrees)."""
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
    """The analysis program of a curve on arrays of (x, y, chi), with the ground speed from the wind triangle."""

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model) -> None:
        self.derivation = derivation
        self.spec = derivation.spec
        self.params = dict(params)
        self.model = model
        self.analysis = load_program(derivation.analysis)
        self.parametric = self.spec.has_projection_state

    def ground_speed(self, chi: np.ndarray) -> np.ndarray:
        """Ground speed (m/s) flying course ``chi`` (rad) in the model's wind."""
        wx, wy = self.model.wind
        return ground_speed(chi, self.model.airspeed, wx, wy)

    def __call__(self, x: np.ndarray, y: np.ndarray, chi: np.ndarray, w: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every program output at the samples (``w``: the projection state of a parametric curve)."""
        state = (w,) if self.parametric else ()
        with np.errstate(all="ignore"):
            out = self.analysis(x, y, chi, self.ground_speed(chi), *state, **self.params)
        return {key: np.broadcast_to(np.asarray(value, dtype=float), x.shape) for key, value in out.items()}

    def projection(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        """The true closest parameter of each point (parametric curves), None for implicit curves."""
        if not self.parametric:
            return None
        from acvf_design.geometry.parametric import project_points

        return project_points(self.spec, x, y)


__all__ = ["CurveEvaluator", "PathEvaluator", "point_dict"]
