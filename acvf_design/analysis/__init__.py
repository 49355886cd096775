"""Analysis: what is computed from simulations and programs.

- :mod:`~acvf_design.analysis.compare` -- several laws on one scenario, beside the published numbers;
- :mod:`~acvf_design.analysis.ocp` -- the minimum-effort optimal-control problem (CasADi + IPOPT);
- :mod:`~acvf_design.analysis.tune` -- gain design by optimisation (least effort under settling and bank limits);
- :mod:`~acvf_design.analysis.verify` -- Lyapunov verification, one check object per claim;
- :mod:`~acvf_design.analysis.interval` -- rigorous interval arithmetic on SymPy expressions;
- :mod:`~acvf_design.analysis.branch_and_bound` -- the branch-and-bound sign prover built on it;
- :mod:`~acvf_design.analysis.sampling` -- V̇ sampling on the compiled kernels;
- :mod:`~acvf_design.analysis.sobol` -- the one scrambled Sobol sampler;
- :mod:`~acvf_design.analysis.boxes` -- the sampled boxes of the verification;
- :mod:`~acvf_design.analysis.montecarlo` -- Monte Carlo convergence from a box of starts, one law or every law in several winds.
"""
