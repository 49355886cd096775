"""Backends generated from one :class:`~acvf_design.program.Program`: NumPy, C99 and CasADi."""

from acvf_design.codegen.c_backend import c_sources
from acvf_design.codegen.numpy_backend import load_function, load_program, numpy_source

__all__ = ["c_sources", "load_function", "load_program", "numpy_source"]
