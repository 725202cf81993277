"""Identification of known second-order models from synthetic noisy duty steps, and rejection of bad ones.

The synthetic steps come from scipy.signal.lsim of K/(T²s² + 2Tζs + 1) on a fine grid with the
input delayed by the dead time, then sampled at the log rate with Gaussian noise added.
"""

import numpy as np
import pytest
from scipy import signal

from ecuboost.errors import ExperimentRejected
from ecuboost.tuning.identify import Limits, identify_step


def synthetic_step(K, zeta, T, delay, fs, du, u0=40.0, y0=150.0, pre=2.0, post=8.0, noise=0.0, seed=0,
                   system=None):
    """Sampled duty step (t s, duty %, p_ic kPa) through ``system`` (default the second-order model)."""
    fine = np.arange(0.0, pre + post, max(min(T, 1.0 / fs) / 50.0, 5e-5))
    u_fine = np.where(fine >= pre + delay, du, 0.0)
    system = system or signal.lti([K], [T * T, 2 * T * zeta, 1.0])
    _, y_fine, _ = signal.lsim(system, u_fine, fine)
    t = np.arange(0.0, pre + post - 1e-9, 1.0 / fs)
    y = y0 + np.interp(t, fine, y_fine) + np.random.default_rng(seed).normal(0.0, noise, len(t))
    return t, np.where(t >= pre, u0 + du, u0), y


CASES = [  # K kPa/%, zeta, T s, delay s, sample rate Hz, duty step %, noise as a fraction of |K du|
    (1.2, 0.5, 0.25, 0.1, 80, 10.0, 0.01),   # thesis-like high speed, 80 Hz log
    (0.35, 0.95, 0.7, 0.0437, 80, 15.0, 0.01),  # low speed, nearly first order
    (2.4, 0.3, 0.15, 0.083, 200, 4.0, 0.01),  # strongly oscillating, fast log
    (0.8, 1.0, 0.6, 0.05, 100, -8.0, 0.01),  # step down, critically damped
    (5.0, 0.7, 1.8, 0.31, 20, 3.0, 0.005),   # slow, large gain, slow log
    (0.05, 0.6, 0.05, 0.012, 1000, 20.0, 0.01),  # small gain, fast process, 1 kHz
]


@pytest.mark.parametrize("K, zeta, T, delay, fs, du, noise", CASES)
@pytest.mark.parametrize("seed", [1, 2])
def test_identifies_known_model(K, zeta, T, delay, fs, du, noise, seed):
    post = max(8.0, 12 * T / min(zeta, 1.0))
    t, u, y = synthetic_step(K, zeta, T, delay, fs, du, post=post, noise=noise * abs(K * du), seed=seed)
    result = identify_step(t, u, y, N_rpm=np.full(len(t), 3000.0))
    assert result.K == pytest.approx(K, rel=0.02)
    assert result.zeta == pytest.approx(zeta, rel=0.04)
    assert result.T == pytest.approx(T, rel=0.04)
    assert abs(result.delay_s - delay) < 1.0 / fs
    assert result.u0_pct == 40.0 and result.u1_pct == 40.0 + du
    assert result.nrmse == pytest.approx(noise, rel=0.25)


def test_noiseless_thesis_estimate():
    # without noise and dead time the section 3.2.1 procedure alone recovers the model
    t, u, y = synthetic_step(1.1, 0.45, 0.3, 0.0, 1000, 10.0)
    thesis = identify_step(t, u, y).thesis
    assert thesis["K"] == pytest.approx(1.1, rel=1e-3)
    assert thesis["zeta"] == pytest.approx(0.45, rel=5e-3)
    assert thesis["T"] == pytest.approx(0.3, rel=5e-3)


def test_thesis_estimate_without_overshoot_uses_rise():
    t, u, y = synthetic_step(0.6, 1.0, 0.5, 0.0, 1000, 10.0)
    thesis = identify_step(t, u, y).thesis
    assert thesis["zeta"] == 1.0
    assert thesis["T"] == pytest.approx(0.5, rel=5e-3)


def test_confidence_intervals_cover_the_truth():
    truth = {"K": 1.2, "zeta": 0.5, "T": 0.25, "delay_s": 0.1}
    hits = {name: 0 for name in truth}
    t, u, clean = synthetic_step(1.2, 0.5, 0.25, 0.1, 80, 10.0)
    for seed in range(20):
        result = identify_step(t, u, clean + np.random.default_rng(seed).normal(0.0, 0.2, len(t)))
        for name, value in truth.items():
            lo, hi = result.ci[name]
            hits[name] += lo <= value <= hi
            assert hi - lo < (2.0 / 80 if name == "delay_s" else 0.1 * value)
    assert min(hits.values()) >= 16  # nominal 95 % of 20


def test_intervals_shrink_with_less_noise():
    widths = []
    t, u, clean = synthetic_step(1.2, 0.5, 0.25, 0.1, 80, 10.0)
    for noise in (0.4, 0.1):
        lo, hi = identify_step(t, u, clean + np.random.default_rng(3).normal(0.0, noise, len(t))).ci["T"]
        widths.append(hi - lo)
    assert widths[1] < 0.5 * widths[0]


def _good(**kw):
    """A good experiment (t, duty, p_ic) with keyword overrides of synthetic_step."""
    args = dict(K=1.2, zeta=0.5, T=0.25, delay=0.1, fs=80, du=10.0, noise=0.1)
    args.update(kw)
    return synthetic_step(**args)


def _rejects(match, t, u, y, N=None, limits=Limits()):
    """Assert identify_step rejects the experiment with a reason matching ``match``."""
    with pytest.raises(ExperimentRejected, match=match):
        identify_step(t, u, y, N, limits)


def test_rejects_short_record_before_step():
    _rejects("too short before", *_good(pre=0.2))


def test_rejects_short_record_after_step():
    _rejects("too short after", *_good(post=0.5))


def test_rejects_record_shorter_than_the_settling():
    # slow process: the recorded part after the step is long enough in samples but not in time
    _rejects("too short after|not settled after", *_good(zeta=1.0, T=1.0, post=2.0))


def test_rejects_no_step():
    t, u, y = _good()
    _rejects("no duty step", t, np.full_like(u, 40.0), y)


def test_rejects_duty_not_held():
    t, u, y = _good()
    u = u + np.where(t > 6.0, 2.0, 0.0)
    _rejects("duty not held after", t, u, y)


def test_rejects_saturating_duty():
    _rejects("leaves the active region", *_good(u0=95.0, du=5.0))


def test_rejects_step_outside_given_active_region():
    _rejects("leaves the active region", *_good(u0=5.0, du=10.0), limits=Limits(active_region_pct=(12.5, 94.5)))


def test_rejects_speed_not_held():
    t, u, y = _good()
    _rejects("engine speed not held", t, u, y, N=np.linspace(3000.0, 3300.0, len(t)))


def test_rejects_no_response():
    t, u, _ = _good()
    y = 150.0 + np.random.default_rng(0).normal(0.0, 0.5, len(t))
    _rejects("no response above noise", t, u, y)


def test_rejects_too_noisy():
    _rejects("too noisy", *_good(noise=2.0))


def test_rejects_unsettled_before():
    t, u, y = _good()
    _rejects("not settled before", t, u, y + np.where(t < 2.0, 2.0 * (t - 2.0), 0.0))


def test_rejects_unsettled_after():
    t, u, y = _good(post=12.0)
    _rejects("not settled after", t, u, y + np.where(t > 8.0, 1.0 * (t - 8.0), 0.0))


def test_rejects_response_the_model_cannot_fit():
    # a strong non-minimum-phase dip (zero at s = +1/0.9) is not a second-order response
    system = signal.lti([-0.9 * 1.2, 1.2], [0.25 ** 2, 2 * 0.25 * 0.9, 1.0])
    _rejects("model does not fit", *_good(system=system, noise=0.02))


def test_rejects_non_finite_samples():
    t, u, y = _good()
    y[300] = np.nan
    _rejects("non-finite", t, u, y)
