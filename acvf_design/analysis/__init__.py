"""Analysis: what is computed from simulations and programs.

- :mod:`~acvf_design.analysis.compare` -- several laws on one scenario, beside the published numbers;
- :mod:`~acvf_design.analysis.ocp` -- the minimum-effort optimal-control problem (CasADi + IPOPT);
- :mod:`~acvf_design.analysis.verify` -- Lyapunov verification, one check object per claim;
- :mod:`~acvf_design.analysis.interval` -- interval arithmetic and the branch-and-bound sign prover;
- :mod:`~acvf_design.analysis.sampling` -- V̇ sampling on the compiled kernels;
- :mod:`~acvf_design.analysis.sobol` -- the one scrambled Sobol sampler;
- :mod:`~acvf_design.analysis.boxes`, :mod:`~acvf_design.analysis.montecarlo` -- sampled boxes, Monte Carlo convergence.
"""
