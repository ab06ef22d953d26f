"""The three H-infinity designs of Section IV-B (work in progress)."""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Design", "lmi_gain", "are_gain", "closed_form_gain", "sigma_hat", "closed_form_gain_norm"]


@dataclass(frozen=True, eq=False)
class Design:
    """A gain ``K`` for the law ``theta' = N^+ K vec e`` and its certificate."""

    name: str
    K: np.ndarray
    gamma: float
    alpha: float = None
    P: np.ndarray = None
    G: np.ndarray = None
    M: np.ndarray = None
    sigma: float = None
    report: dict = field(default_factory=dict)


def lmi_gain(Bw, gamma, *, objective="min_gain_norm", margin=1e-6):
    """Theorem 1 (LMI (9))."""
    raise NotImplementedError


def are_gain(Bw, gamma, alpha, M):
    """Theorem 2 (ARE (11))."""
    raise NotImplementedError


def closed_form_gain(Bw, gamma, alpha):
    """Corollary 1, eq. (14)."""
    raise NotImplementedError


def sigma_hat(Bw, gamma):
    """Corollary 1's sigma."""
    raise NotImplementedError


def closed_form_gain_norm(Bw, gamma, alpha):
    """Corollary 1's norm formula."""
    raise NotImplementedError
