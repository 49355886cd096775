"""The OCP gap: each law's effort beside the minimum-effort bound at its settling time, and the bound's Pareto front.

Thin script: the study is :func:`acvf_design.studies.ocp_gap.gap_studies`; this writes ``ocp_gap.json`` and one figure per
scenario (``ocp_gap_<scenario>.png``) into --out. Run: `python studies/ocp_gap.py --out results/`
(``--scenario table1`` for one scenario, ``--intervals`` and ``--laws`` for a quicker run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.ocp_gap import study_main

if __name__ == "__main__":
    sys.exit(study_main())
