"""Studies: the paper's reproduction, the sensitivity studies, the optimality gap, the general curves, the benchmark.

Every study registers in :mod:`~acvf_design.studies.registry` and returns a
:class:`~acvf_design.studies.registry.StudyResult`; :mod:`~acvf_design.studies.catalog` runs one by name
(the scripts in the repository's ``studies/`` folder and the report call the same functions).
"""
