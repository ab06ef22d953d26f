"""Metrics: ratios, H-infinity norm, effort, gain matching."""

import numpy as np
import pytest

from dqlib import (algebra, closed_form_gain, control_effort, disturbance_gain, frequency_response,
                   hinf_norm, l2_gain, match_baseline_gain, noise_to_error_ratio)


def test_ratios_on_known_signals():
    t = np.linspace(0, 2 * np.pi, 20001)
    omega = np.cos(t)[:, None]
    e = np.column_stack([0.3 * np.cos(t), 0.4 * np.cos(t)])   # ||e|| = 0.5 |cos|
    assert np.isclose(noise_to_error_ratio(t, e, omega), 0.5, rtol=1e-9)
    assert np.isclose(l2_gain(t, e, omega), 0.5, rtol=1e-9)


def test_hinf_norm_symmetric_K_peaks_at_zero_frequency():
    rng = np.random.default_rng(1)
    Bw = disturbance_gain(algebra.random_unit(rng), rng.standard_normal(8))
    K = closed_form_gain(Bw, 0.01, 2.0).K
    dc = np.linalg.norm(np.linalg.solve(K, Bw), 2)
    assert np.isclose(hinf_norm(K, Bw), dc, rtol=1e-9)
    w = np.logspace(-2, 6, 2000)
    assert np.all(frequency_response(K, Bw, w) <= dc * (1 + 1e-12))


@pytest.mark.parametrize("seed", [2, 3, 4])
def test_hinf_norm_nonsymmetric_K_matches_dense_sweep(seed):
    rng = np.random.default_rng(seed)
    # lightly damped complex modes: a resonant peak away from w = 0
    A = rng.standard_normal((8, 8))
    K = 0.2 * np.eye(8) + (A - A.T) * 2 + 0.1 * rng.standard_normal((8, 8))
    K += (0.05 - np.min(np.linalg.eigvals(K).real)) * np.eye(8)
    Bw = rng.standard_normal((8, 2))
    norm = hinf_norm(K, Bw)
    w = np.linspace(0, 30, 30001)
    response = frequency_response(K, Bw, w)
    peak = np.argmax(response)
    assert peak > 0                           # the peak is not at w = 0 for these K
    fine = np.linspace(w[max(peak - 1, 0)], w[peak + 1], 20001)   # refine: spacing 1e-7 rad/s
    sweep = max(response.max(), frequency_response(K, Bw, fine).max())
    assert sweep <= norm * (1 + 1e-9)
    assert norm <= sweep * (1 + 1e-8)


def test_hinf_norm_unstable_is_inf():
    assert hinf_norm(-np.eye(8), np.ones((8, 1))) == np.inf


def test_control_effort():
    td = np.array([[3.0, 4.0], [0.0, 0.0]])
    assert np.allclose(control_effort(td), [5.0, 0.0])
    with pytest.raises(ValueError):
        control_effort(np.ones(3))


def test_match_baseline_gain_brent():
    ratio = lambda k: 1.0 / k
    assert np.isclose(match_baseline_gain(0.25, ratio, (1.0, 10.0)), 4.0, rtol=1e-9)
    with pytest.raises(ValueError, match="bracket"):
        match_baseline_gain(0.25, ratio, (5.0, 10.0))
    with pytest.raises(ValueError, match="bracket"):
        match_baseline_gain(0.25, ratio, (0.0, 10.0))


def test_bad_series():
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="rows"):
        noise_to_error_ratio(t, np.ones((4, 8)), np.ones((5, 1)))
    with pytest.raises(ValueError, match="zero"):
        l2_gain(t, np.ones((5, 8)), np.zeros((5, 1)))
    with pytest.raises(ValueError, match="increasing"):
        l2_gain(t[::-1], np.ones((5, 8)), np.ones((5, 1)))


def test_batched_ratio_equals_the_one_run_ratio_and_marks_diverged_runs():
    from dqlib.metrics import noise_to_error_ratios

    rng = np.random.default_rng(4)
    t = np.linspace(0.0, 2.0, 301)
    e = rng.normal(size=(5, t.size, 8))
    e[3, 200:] = np.nan
    w = np.cos(3 * t)[:, None] * np.array([1.0, 0.5])
    batch = noise_to_error_ratios(t, e, w)
    for i in (0, 1, 2, 4):
        assert batch[i] == pytest.approx(noise_to_error_ratio(t, e[i], w), rel=1e-13)
    assert batch[3] == np.inf
    per_run = noise_to_error_ratios(t, e, np.stack([w, 2 * w, w, w, w]))
    assert per_run[1] == pytest.approx(batch[1] / 2, rel=1e-13)
    with pytest.raises(ValueError, match="e must have shape"):
        noise_to_error_ratios(t, e[0], w)
    with pytest.raises(ValueError, match="omega must have shape"):
        noise_to_error_ratios(t, e, w[:-1])
    with pytest.raises(ValueError, match="identically zero"):
        noise_to_error_ratios(t, e, 0 * w)
