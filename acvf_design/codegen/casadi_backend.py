"""Transitional: moved to :mod:`acvf_design.codegen.casadi.function`."""

from acvf_design.codegen.casadi.function import *  # noqa: F403
from acvf_design.codegen.casadi.function import casadi_function, casadi_terms, to_casadi  # noqa: F401
