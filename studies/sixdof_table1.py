"""Table I scaled to the J3Cub's speed on JSBSim 6-DoF, every law beside the kinematic model.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sixdof_table1"); this writes its figures and
data files into --out. Run: `python studies/sixdof_table1.py --out results/`.
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sixdof_table1"))
