"""Backends generated from one :class:`~acvf_design.program.Program`: NumPy, C99, CasADi, and the compiled kernels.

- :mod:`~acvf_design.codegen.printers`, :mod:`~acvf_design.codegen.templating` -- SymPy printers and the jinja2 templates;
- :mod:`~acvf_design.codegen.numpy_backend` -- the standalone NumPy and scalar ``math`` modules;
- :mod:`~acvf_design.codegen.c_backend` -- ``guidance.c``/``guidance.h`` (C99, no allocation);
- :mod:`~acvf_design.codegen.casadi_backend` -- the CasADi function (a tree walk);
- :mod:`~acvf_design.codegen.c_kernel`, :mod:`~acvf_design.codegen.compiler`, :mod:`~acvf_design.codegen.program_kernel`
  -- the batched C kernels, compiled at run time and cached;
- :mod:`~acvf_design.codegen.load` -- the one loader from a program to a callable.
"""
