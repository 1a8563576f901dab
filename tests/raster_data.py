"""A made-up run for the tests of the raster figures, importable without matplotlib."""

from __future__ import annotations

import numpy as np


class Robot:
    name = "toy"
    joint_names = ["slide", "turn"]
    joint_types = ["prismatic", "revolute"]
    effort_limits = np.array([50.0, np.inf])


class Traj:
    """A made-up run: slide follows 0.2 sin(2 pi t) (m), turn 0.5 t (rad), both after a step reference."""

    def __init__(self, n_samples: int = 2001) -> None:
        self.robot = Robot()
        self.n = 2
        self.t = np.linspace(0.0, 2.0, n_samples)
        self.q = np.column_stack([0.2 * np.sin(2 * np.pi * self.t), 0.5 * self.t])
        self.q_ref = np.column_stack([np.full_like(self.t, 0.1), np.where(self.t > 0.5, 1.0, 0.0)])
        self.qd = np.gradient(self.q, self.t, axis=0)
        self.qd_ref = np.zeros_like(self.q)
        self.qdd = np.gradient(self.qd, self.t, axis=0)
        self.tau = np.column_stack([40 * np.cos(3 * self.t), np.sin(self.t)])

    @property
    def error(self) -> np.ndarray:
        return self.q_ref - self.q
