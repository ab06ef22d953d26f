"""Performance metrics (work in progress)."""

__all__ = ["noise_to_error_ratio", "l2_gain", "hinf_norm", "frequency_response", "control_effort",
           "match_baseline_gain"]


def noise_to_error_ratio(t, e, omega):
    raise NotImplementedError


def l2_gain(t, e, omega):
    raise NotImplementedError


def hinf_norm(K, Bw):
    raise NotImplementedError


def frequency_response(K, Bw, w):
    raise NotImplementedError


def control_effort(theta_dot):
    raise NotImplementedError


def match_baseline_gain(target_ratio, simulate_ratio, bracket):
    raise NotImplementedError
