"""Tests of sensor realism: exhaust pulsation at N/30 Hz aliased by 80 Hz sampling (thesis 2.2.1), 2 Hz low-pass."""

import numpy as np
import pytest

from ecuboost.plant import load_plant_parameters

from ecuboost.sim import Conditions, Schedule, simulate_open_loop

from ecuboost.numeric import apparent_frequency_Hz, lowpass, pulsation_frequency_Hz


def test_pulsation_frequency_and_its_alias_at_80_hz():
    assert pulsation_frequency_Hz(2500.0) == pytest.approx(83.333, abs=1e-3)
    assert apparent_frequency_Hz(pulsation_frequency_Hz(2500.0), 80.0) == pytest.approx(3.333, abs=1e-3)
    assert apparent_frequency_Hz(pulsation_frequency_Hz(2400.0), 80.0) == pytest.approx(0.0, abs=1e-9)
    assert apparent_frequency_Hz(pulsation_frequency_Hz(4000.0), 80.0) == pytest.approx(26.667, abs=1e-3)
    assert apparent_frequency_Hz(30.0, 80.0) == 30.0


def dominant_frequency(x, fs):
    """Frequency (Hz) of the largest non-DC peak of x sampled at fs (Hz), by numpy's FFT with a Hann window."""
    x = (x - np.mean(x)) * np.hanning(len(x))
    spectrum = np.abs(np.fft.rfft(x))
    return np.fft.rfftfreq(len(x), d=1.0 / fs)[1:][np.argmax(spectrum[1:])]


@pytest.mark.parametrize("N, fs, expected", [(2500.0, 80.0, 10.0 / 3.0), (3000.0, 80.0, 20.0), (2500.0, 100.0, 16.667)])
def test_sampled_simulation_shows_the_aliased_pulsation(N, fs, expected):
    params = load_plant_parameters().with_overrides({"sensor.pulsation_kPa": 2.0})
    cols = simulate_open_loop(params, Schedule.constant(N, 100.0, 40.0), 12.0, sample_rate_Hz=fs,
                              conditions=Conditions(warmup_s=10.0))
    assert dominant_frequency(cols["p_ic"], fs) == pytest.approx(expected, abs=0.1)
    tone = cols["p_ic"] - cols["p_ic_smooth"]
    assert np.sqrt(2.0 * np.mean(tone**2)) == pytest.approx(2.0, abs=0.05)


def test_2_hz_butterworth_removes_the_aliased_tone_and_keeps_the_slow_ramp():
    fs = 80.0
    t = np.arange(0, 40, 1 / fs)
    slow = 120.0 + 0.5 * t
    noisy = slow + 2.0 * np.sin(2 * np.pi * 10 / 3 * t)
    filtered = lowpass(noisy, fs)
    inner = slice(200, -200)
    assert np.max(np.abs(filtered[inner] - slow[inner])) < 0.1
    # cutoff at 2 Hz: the Butterworth passes half the power there, twice (forward and backward) -> amplitude 1/2
    tone = lowpass(np.sin(2 * np.pi * 2.0 * t), fs)
    assert np.max(np.abs(tone[inner])) == pytest.approx(0.5, abs=0.01)
