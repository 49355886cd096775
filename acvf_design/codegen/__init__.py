"""Backends generated from one :class:`~acvf_design.program.Program`.

- :mod:`~acvf_design.codegen.straight_line` -- the common-subexpression pass (cached) and exact float literals every backend shares;
- :mod:`~acvf_design.codegen.expr_store` -- SymPy expressions to JSON data and back, for the on-disk caches;
- :mod:`~acvf_design.codegen.templating` -- the jinja2 environment over ``templates/`` and ``c99/templates/``;
- :mod:`~acvf_design.codegen.python` -- the printers, the standalone NumPy module and the scalar ``math`` module;
- :mod:`~acvf_design.codegen.c99` -- ``guidance.c``/``guidance.h`` (C99, no allocation);
- :mod:`~acvf_design.codegen.casadi` -- the CasADi function (a tree walk, no text);
- :mod:`~acvf_design.codegen.compiler` -- C compiled at run time into a shared library, cached by hash;
- :mod:`~acvf_design.codegen.c_kernel` -- the batched closed-loop and array-evaluation kernels in C;
- :mod:`~acvf_design.codegen.numba_kernel` -- the same batched kernel in numba (for ``acvf bench``);
- :mod:`~acvf_design.codegen.flight` -- the flight-stack program (frame, commands, status flags);
- :mod:`~acvf_design.codegen.vectors` -- test vectors of a program at 30 digits;
- :mod:`~acvf_design.codegen.load` -- the one loader from a program to a callable.
"""
