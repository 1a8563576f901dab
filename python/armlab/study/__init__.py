"""Studies over many simulations: design sweeps (:mod:`~armlab.study.sweep`), gain tuning
(:mod:`~armlab.study.tune`) and Monte Carlo robustness (:mod:`~armlab.study.robustness`), run locally
or on Dask.
"""
