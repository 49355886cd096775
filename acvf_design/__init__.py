"""acvf_design: design and check arccosine vector-field path-following guidance for UAVs."""

__version__ = "0.1.0"
