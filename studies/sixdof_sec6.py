"""The paper's Sec. VI experiment (y = 0.8 sin(pi x), 0.3 m/s) on a reduced-order multirotor: Fig. 6.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sixdof_sec6"); this writes its figures and
data files into --out. Run: `python studies/sixdof_sec6.py --out results/`.
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sixdof_sec6"))
