"""Control laws (work in progress)."""

__all__ = ["HInfController", "BaselineController"]


class HInfController:
    """theta' = N^+ K vec e."""

    def __init__(self, K, name="H-infinity"):
        self.K = K
        self.name = name

    def __call__(self, x_m, J, x_d):
        raise NotImplementedError

    def error(self, x_m, x_d):
        raise NotImplementedError


class BaselineController:
    """theta' = J^+ k vec(x_d - x_m) [11]."""

    def __init__(self, k, name="baseline [11]"):
        self.k = k
        self.name = name

    def __call__(self, x_m, J, x_d):
        raise NotImplementedError

    def error(self, x_m, x_d):
        raise NotImplementedError
