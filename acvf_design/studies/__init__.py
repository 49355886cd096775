"""Studies: the paper's reproduction, the sensitivity studies, the optimality gap, the general curves, the benchmark.

Every study registers in :mod:`~acvf_design.studies.registry` and returns a
:class:`~acvf_design.studies.registry.StudyResult`; :mod:`~acvf_design.studies.catalog` runs one by name
(``acvf study NAME`` and the report's sections call the same functions).
"""
