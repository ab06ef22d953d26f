"""Closed-loop simulation (work in progress)."""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Trajectory", "simulate_error_model", "simulate_robot"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated run."""

    t: np.ndarray
    e: np.ndarray
    omega: np.ndarray
    model: str
    q: np.ndarray = None
    x: np.ndarray = None
    theta_dot: np.ndarray = None
    u: np.ndarray = None
    info: dict = field(default_factory=dict)


def simulate_error_model(K, Bw, omega, t_eval, e0=None, **kwargs):
    raise NotImplementedError


def simulate_robot(robot, controller, q0, x_d, B, omega, t_eval, **kwargs):
    raise NotImplementedError
