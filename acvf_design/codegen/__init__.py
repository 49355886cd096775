"""Backends generated from one :class:`~acvf_design.program.Program`, one folder per backend (printer, source, templates).

- :mod:`~acvf_design.codegen.common` -- the common-subexpression pass and exact float literals every backend shares;
- :mod:`~acvf_design.codegen.templating` -- the jinja2 environment over the backends' ``templates/`` folders;
- :mod:`~acvf_design.codegen.python` -- the standalone NumPy module and the scalar ``math`` module;
- :mod:`~acvf_design.codegen.c99` -- ``guidance.c``/``guidance.h`` (C99, no allocation);
- :mod:`~acvf_design.codegen.casadi` -- the CasADi function (a tree walk, no text);
- :mod:`~acvf_design.codegen.c_kernel` -- the batched C kernels, compiled at run time and cached;
- :mod:`~acvf_design.codegen.numba_kernel` -- the same batched kernel in numba (for ``acvf bench``);
- :mod:`~acvf_design.codegen.load` -- the one loader from a program to a callable.
"""
