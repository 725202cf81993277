"""Hidden-effect tests: synthetic data from a truth plant with 0-2 hidden effects; the analysis must name them.

Each seed draws the effects, their magnitudes, operating points, noise and sample rate. A hidden effect
counts as detected when it is supported, its parameters are within the tolerance of its effect's
``matches`` and its held-out gain is positive. Any supported effect that was not hidden is a false positive.
Position dynamics are judged by their step response (T and beta trade off when the data's bandwidth
is low): the estimated and the true eq 2.6 step responses may differ by at most 5 % of the step.
Each sweep is one test per seed; its rates are judged once over its seeds (tests/sweeps.py).
"""

import zlib

import numpy as np
import pytest
import rates
import sweeps
import synthetic

from ecuboost.analysis import extend, loading
from ecuboost.analysis.model import nominal_model
from oracles import ORACLES

EFFECT_SEEDS = range(100, 120)
CLEAN_SEEDS = range(500, 508)
PLANT_EFFECT_SEEDS = range(300, 308)
PLANT_CLEAN_SEEDS = range(600, 603)
SLOW_EFFECT_SEEDS = range(1000, 1150)
SLOW_CLEAN_SEEDS = range(2000, 2050)
SLOW_PLANT_EFFECT_SEEDS = range(3000, 3060)
SLOW_PLANT_CLEAN_SEEDS = range(4000, 4020)
SENSOR_SEEDS = range(150, 156)
SLOW_SENSOR_SEEDS = range(5000, 5040)
SHORT_EFFECT_SEEDS = range(20_000, 20_040)
SHORT_CLEAN_SEEDS = range(30_000, 30_010)
SHORT_LENGTH_S = (5.0, 15.0)
"""Short records: length (s) drawn per seed, validated by blocked or leave-one-step-out cross-validation."""


def run_seed(seed, n_effects=None, generator=synthetic.generate):
    """Analyse one synthetic record; return (hidden effects, {name: finding} supported, fs_hz, duration s).

    A closed-loop generator also returns the calibration the ECU ran; the analysis is given it.
    """
    cols, truth, *calibration = generator(seed, n_effects=n_effects)
    data = loading.prepare(cols, f"seed {seed}")
    analysis = extend.analyse(data, calibration=calibration[0] if calibration else None)
    supported = [f for f in analysis.findings if f.supported]
    if len({f.name for f in supported}) < len(supported):
        raise AssertionError(f"seed {seed}: one effect supported on two signals: {[(f.name, f.signal) for f in supported]}")
    return truth, {f.name: f for f in supported}, data.fs_hz, round(len(data) / data.fs_hz, 3)


def hidden_on(params, finding):
    """Whether ``finding`` is on the sensor the hidden effect ``params`` names (any, if it names none)."""
    return finding.signal == params.get("sensor", finding.signal)


def score_seed(seed, n_effects, generator):
    """One record's hidden effect names, those detected, the false positives and the failure descriptions."""
    truth, found, fs_hz, duration_s = run_seed(seed, n_effects, generator)
    hits, failures = set(), []
    for name, params in truth.items():
        f = found.get(name)
        if (f is not None and hidden_on(params, f) and ORACLES[name].matches(params, f.parameters, fs_hz)
                and f.gain["heldout"]["relative_gain"] > 0):
            hits.add(name)
        else:
            failures.append(f"seed {seed}: {name} {params} -> {(f.signal, f.parameters) if f else 'not supported'}")
    false_pos = set(found) - set(truth)
    failures += [f"seed {seed}: false positive {name} {found[name].parameters} (hidden {truth})" for name in false_pos]
    rates.add(generator.__name__, duration_s, set(truth), hits, false_pos)
    return set(truth), hits, false_pos, failures


def score(seeds, n_effects, generator):
    """Per-effect detection counts and false positives over ``seeds``; also the list of failure descriptions."""
    hidden, detected, false_pos, failures = {}, {}, {}, []
    for seed in seeds:
        truth, hits, spurious, missed = score_seed(seed, n_effects, generator)
        for name in truth:
            hidden[name] = hidden.get(name, 0) + 1
            detected[name] = detected.get(name, 0) + (name in hits)
        for name in spurious:
            false_pos[name] = false_pos.get(name, 0) + 1
        failures += missed
    return hidden, detected, false_pos, failures


def check_seed(sweep, seed, n_effects, generator):
    """One seed of a sweep: record its outcome for the sweep's rates; a clean record must give no finding."""
    truth, hits, false_pos, failures = score_seed(seed, n_effects, generator)
    clean = n_effects == 0
    sweep.record({"effect_records": int(not clean), "clean_records": int(clean), "hidden": len(truth),
                  "detected": len(hits), "false_positives": 0 if clean else len(false_pos),
                  "clean_findings": len(false_pos) if clean else 0}, failures)
    if clean and sweep.expected_miss is None:
        assert not failures, failures


def report(capsys, title, hidden, detected, false_pos, runs):
    """Print per-effect detection and false-positive rates."""
    with capsys.disabled():
        print(f"\n{title}: {runs} records")
        for name in sorted(set(hidden) | set(false_pos)):
            n = hidden.get(name, 0)
            rate = f"{detected.get(name, 0)}/{n} = {detected.get(name, 0) / n:.0%}" if n else "-"
            print(f"  {name:22s} detected {rate:14s} false positives {false_pos.get(name, 0)}/{runs}")


def check(capsys, effect_seeds, clean_seeds, generator):
    """Run effect and clean seeds, print rates, assert detection >= 95 % and no false positive on clean data."""
    hidden, detected, false_pos, failures = score(effect_seeds, None, generator)
    report(capsys, f"hidden effects ({generator.__name__})", hidden, detected, false_pos, len(effect_seeds))
    _, _, clean_fp, clean_failures = score(clean_seeds, 0, generator)
    report(capsys, f"clean data ({generator.__name__})", {}, {}, clean_fp, len(clean_seeds))
    total = sum(hidden.values())
    rate = sum(detected.values()) / total
    assert not clean_failures, clean_failures
    assert rate >= sweeps.MIN_DETECTION, (rate, failures)
    spurious = sum(false_pos.values()) / len(effect_seeds)
    assert spurious <= 1.0 - sweeps.MIN_DETECTION, (spurious, failures)


@sweeps.seeds(EFFECT_SEEDS, CLEAN_SEEDS)
def test_hidden_effects_are_found_and_clean_data_gives_none(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate)


@sweeps.seeds(SENSOR_SEEDS, CLEAN_SEEDS[:2])
def test_sensor_effects_on_the_actuator_signals_are_found(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_sensor)


@pytest.mark.slow
@sweeps.seeds(SLOW_SENSOR_SEEDS, SLOW_CLEAN_SEEDS[:10])
def test_sensor_effects_on_the_actuator_signals_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_sensor)


@sweeps.seeds(PLANT_EFFECT_SEEDS, PLANT_CLEAN_SEEDS)
def test_hidden_effects_in_plant_simulations_are_found(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_plant)


@pytest.mark.slow
@sweeps.seeds(SLOW_EFFECT_SEEDS, SLOW_CLEAN_SEEDS)
def test_hidden_effects_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate)


@pytest.mark.slow
@sweeps.seeds(SLOW_PLANT_EFFECT_SEEDS, SLOW_PLANT_CLEAN_SEEDS)
def test_hidden_effects_in_plant_simulations_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_plant)


@pytest.mark.parametrize("name", synthetic.ACTUATOR_EFFECTS)
def test_each_effect_alone_is_found_with_its_parameter(name):
    rng = np.random.default_rng(zlib.crc32(name.encode()) % 1000)
    effect = {name: ORACLES[name].draw(rng, nominal_model())}
    cols, truth = synthetic.generate(7, effects=effect)
    data = loading.prepare(cols, name)
    found = {f.name: f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == {name}, {n: f.parameters for n, f in found.items()}
    assert ORACLES[name].matches(truth[name], found[name].parameters, data.fs_hz), found[name].parameters
    assert found[name].gain["heldout"]["after"] < found[name].gain["heldout"]["before"]


@sweeps.seeds(SHORT_EFFECT_SEEDS[:4], SHORT_CLEAN_SEEDS[:2])
@pytest.mark.parametrize("generator", (synthetic.generate, synthetic.generate_plant), ids=lambda g: g.__name__)
def test_hidden_effects_in_short_records_are_found(sweep, generator, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.with_length(generator, *SHORT_LENGTH_S))


@pytest.mark.slow
@sweeps.seeds(SHORT_EFFECT_SEEDS, SHORT_CLEAN_SEEDS)
@pytest.mark.parametrize("generator", (synthetic.generate, synthetic.generate_plant), ids=lambda g: g.__name__)
def test_hidden_effects_in_short_records_many_seeds(sweep, generator, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.with_length(generator, *SHORT_LENGTH_S))


def closed_loop_seed(seed, n_effects=None):
    """Closed-loop record for ``seed``: a feedforward error per speed unless n_effects == 0."""
    rng = np.random.default_rng(seed)
    effects = {} if n_effects == 0 else {"feedforward_error": ORACLES["feedforward_error"].draw(rng, None)}
    return synthetic.generate_closed_loop(seed, effects)


def pull_seed(seed, n_effects=None):
    """Closed-loop pull for ``seed`` (5-15 s, 5-20 Hz jittered, ECU-log columns): a smooth correction over speed.

    Corrections of 2.5-4 % keep boost inside the shipped calibration's integrator band, so the pull reaches
    its target (larger ones leave boost below target for good: nothing on target to learn from).
    """
    rng = np.random.default_rng(seed)
    speeds = synthetic.load_calibration().ff_N
    effects = {} if n_effects == 0 else {
        "feedforward_error": ORACLES["feedforward_error"].draw(rng, None, speeds, magnitude_pct=(2.5, 4.0), smooth=True)}
    return synthetic.generate_pull(seed, effects)


@sweeps.seeds(range(700, 703), range(800, 802))
def test_feedforward_error_in_closed_loop_data(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, closed_loop_seed)


@pytest.mark.slow
@sweeps.seeds(range(7000, 7015), range(8000, 8008))
def test_feedforward_error_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, closed_loop_seed)


@sweeps.seeds(range(900, 904), range(950, 952))
def test_feedforward_error_in_short_sparse_pulls(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, pull_seed)


@pytest.mark.slow
@sweeps.seeds(range(9000, 9030), range(9500, 9510))
def test_feedforward_error_in_pulls_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, pull_seed)
