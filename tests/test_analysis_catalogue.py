"""The catalogue over every signal: drift with any slow signal, sensor effects and boost gain on every measured signal.

Rates are printed per effect for each generator; detection must reach 95 % with no false positive on clean seeds.
"""

import numpy as np
import pytest
import synthetic
from test_analysis_hidden import check

from ecuboost.analysis import extend, loading
from ecuboost.analysis.effects import EFFECTS
from ecuboost.analysis.effects.position import is_slow


def test_a_slow_signal_is_one_its_moving_average_follows():
    t = np.arange(0.0, 60.0, 0.02)
    rng = np.random.default_rng(3)
    assert is_slow(np.cos(2 * np.pi * t / 40.0), 50.0)
    assert is_slow(290.0 + 0.3 * t + rng.normal(0.0, 0.2, t.size), 50.0)  # warming up by 18 K, 0.2 K noise
    assert not is_slow(np.where(np.sin(2 * np.pi * t / 10.0) > 0, 4000.0, 2500.0), 50.0)  # speed steps every 5 s
    assert not is_slow(rng.normal(size=t.size), 50.0)
    assert not is_slow(np.full(t.size, 101.3), 50.0)


def test_a_parameter_drifting_with_any_slow_signal_is_found_with_the_signal_named(capsys):
    check(capsys, range(120, 126), range(520, 523), synthetic.generate_drift)


def test_sensor_effects_and_boost_gain_on_every_measured_signal_are_found(capsys):
    check(capsys, range(160, 170), range(560, 563), synthetic.generate_signals)


@pytest.mark.parametrize("name, signal", [(n, s) for n, signals in synthetic.SIGNAL_EFFECTS.items() for s in signals])
def test_each_sensor_effect_on_each_signal_is_found_with_its_parameter(name, signal):
    rng = np.random.default_rng(len(name) * 31 + len(signal))
    parameters = EFFECTS[name].draw(rng, None, signal) if name == "gain_error" else EFFECTS[name].draw(rng, None)
    effects = {name: dict(parameters, sensor=signal)}
    cols, _ = generate_with(effects, seed=len(name) + 7 * len(signal))
    data = loading.prepare(cols, f"{name} on {signal}")
    found = {(f.name, f.signal): f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == {(name, signal)}, {k: f.parameters for k, f in found.items()}
    assert EFFECTS[name].matches(effects[name], found[name, signal].parameters, data.fs_hz), found[name, signal].parameters


def generate_with(effects, seed, duration_s=40.0, fs_hz=80.0):
    """``synthetic.generate_signals`` with the given hidden ``effects`` instead of drawn ones."""
    return synthetic.generate_signals(seed, duration_s=duration_s, fs_hz=fs_hz, effects=effects)


@pytest.mark.slow
def test_drift_many_seeds(capsys):
    check(capsys, range(1200, 1240), range(2200, 2210), synthetic.generate_drift)


@pytest.mark.slow
def test_sensor_effects_and_boost_gain_many_seeds(capsys):
    check(capsys, range(1300, 1360), range(2300, 2315), synthetic.generate_signals)
