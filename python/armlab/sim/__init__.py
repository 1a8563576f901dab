"""Control and simulation: controllers (:mod:`~armlab.sim.control`), references
(:mod:`~armlab.sim.trajectory`), the closed loop in the core (:mod:`~armlab.sim.simulate`), step and
tracking metrics (:mod:`~armlab.sim.metrics`) and task scenarios (:mod:`~armlab.sim.scenarios`).
"""
