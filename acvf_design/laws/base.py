"""The law interface: a law turns a path's :class:`~acvf_design.geometry.level_set.Geometry` into a Program.

Every law outputs at least ``e, chi_t, chi_t_dot, chi_d, chi_tilde, chi_c`` (the generated-code
contract of ``docs/conventions.md``); the simulator flies ``chi_dot = alpha (chi_c - chi)``.
Laws that command a turn rate ``omega`` directly set ``chi_c = chi + omega/alpha`` so that the course
model passes ``omega`` through exactly.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.geometry.level_set import Geometry
from acvf_design.program import Param, Program

#: Outputs every guidance program returns, in order.
REQUIRED_OUTPUTS = ("e", "chi_t", "chi_t_dot", "chi_d", "chi_tilde", "chi_c")

CHI_D = sym.real("chi_d")
CHI_TILDE = sym.real("chi_tilde")
OMEGA = sym.real("omega")
CHI_C = sym.real("chi_c")
#: The lateral acceleration (m/s²) of a law that commands a bank atan(a_cmd / g) (L1, NPFG, GVF): the
#: vehicle model flies that coordinated turn (sim.model.course_rate) instead of α(χ_c − χ).
A_CMD = sym.real("a_cmd")
DELTA = sym.real("delta")
DELTA_DE = sym.real("ddelta_de")
CHI_D_DOT = sym.real("chi_d_dot")

#: The course-model constant of eq. (3); it cancels from chi_dot for every law here.
ALPHA = Param(
    "alpha",
    1.0,
    "course-model constant α of eq. (3), 1/s (cancels from χ̇ under every law here)",
    "paper eq. (3); value not given in the paper, it cancels",
)


def wrap(angle: sp.Expr) -> sp.Expr:
    """``angle`` wrapped to (-pi, pi] as ``atan2(sin a, cos a)`` (smooth, exact at the branch cut).

    Parameters
    ----------
    angle
        An angle (rad), symbolic.

    Returns
    -------
    sympy.Expr
        The wrapped angle.

    Examples
    --------
    >>> import sympy as sp
    >>> wrap(sp.Symbol("a", real=True))
    atan2(sin(a), cos(a))
    """
    return sp.atan2(sp.sin(angle), sp.cos(angle))


def sat(z: sp.Expr) -> sp.Expr:
    """The saturation of eq. (20): ``z`` clipped to [-1, 1].

    Parameters
    ----------
    z
        The argument, symbolic.

    Returns
    -------
    sympy.Expr
        ``Min(1, Max(-1, z))``.

    Examples
    --------
    >>> import sympy as sp
    >>> sat(sp.Symbol("z", real=True)), sat(sp.Float(2.5))
    (Min(1, Max(-1, z)), 1)
    """
    return sp.Min(1, sp.Max(-1, z))


class Law(ABC):
    """A guidance law, defined once symbolically; every backend is generated from :meth:`program`.

    Subclasses set the class attributes and implement :meth:`law_steps`.

    Examples
    --------
    >>> from acvf_design.laws import get_law
    >>> law = get_law("proposed")
    >>> isinstance(law, Law), law.name, law.reconstruction
    (True, 'proposed', False)
    """

    name: ClassVar[str]
    title: ClassVar[str]
    citation: ClassVar[str]
    params: ClassVar[tuple[Param, ...]]
    #: True where the formula is our reconstruction of a law whose formula is not available to us.
    reconstruction: ClassVar[bool] = False

    @abstractmethod
    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Steps after the geometry's; they must assign ``chi_d``, ``chi_tilde`` and ``chi_c``."""

    def extra_outputs(self) -> tuple[str, ...]:
        """Outputs beyond :data:`REQUIRED_OUTPUTS` (for reports and verification)."""
        return ()

    def program(self, geometry: Geometry) -> Program:
        """The law on ``geometry`` as a :class:`~acvf_design.program.Program` named ``acvf_guidance``.

        Parameters
        ----------
        geometry
            The error map of the path (:func:`acvf_design.geometry.geometry`).

        Returns
        -------
        Program
            The geometry's steps, then the law's, with any course-hold guard applied; outputs
            :data:`REQUIRED_OUTPUTS`, then the law's and the geometry's extra outputs.

        Examples
        --------
        >>> from acvf_design.geometry import geometry
        >>> from acvf_design.laws import get_law
        >>> from acvf_design.paths import parse_path
        >>> program = get_law("proposed").program(geometry(parse_path("0.008*x**2")))
        >>> program.name, program.outputs[:6] == REQUIRED_OUTPUTS
        ('acvf_guidance', True)
        """
        steps = geometry.apply_guard(geometry.steps() + self.law_steps(geometry))
        header = (
            f"path: {geometry.spec.text}",
            f"  {geometry.describe()}",
            f"law: {self.name} -- {self.title}",
            f"  {self.citation}" + ("  [RECONSTRUCTION: the published formula is not available]" if self.reconstruction else ""),
            "parameters: " + ", ".join(f"{p.name} = {p.default!r}" for p in self.params),
        )
        return Program(
            name="acvf_guidance",
            inputs=geometry.inputs,
            params=self.params + geometry.spec.family_params(),
            steps=tuple(steps),
            outputs=REQUIRED_OUTPUTS + self.extra_outputs() + geometry.extra_outputs(),
            header=header,
        )


__all__ = [
    "ALPHA",
    "A_CMD",
    "CHI_C",
    "CHI_D",
    "CHI_D_DOT",
    "CHI_TILDE",
    "DELTA",
    "DELTA_DE",
    "OMEGA",
    "REQUIRED_OUTPUTS",
    "Law",
    "sat",
    "wrap",
]
