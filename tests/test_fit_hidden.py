"""Hidden engines recorded as an ECU logs them: the fit recovers what the record identifies, within its intervals,
and predicts held-out boost near the noise floor (the hidden engine's own prediction error on the log)."""

import json

import pytest

import fit_rates
import sweeps

DEFAULT_CASES = (("pull", 10.0, 3), ("pull", 10.0, 8), ("steps", 10.0, 8))
"""(generator, length s, seed) fitted in the default run."""
SWEEP_SEEDS = range(10)
SWEEP_LENGTHS_S = (10.0, 30.0)


@pytest.fixture(scope="module")
def default_rows():
    return [fit_rates.row(seed, kind, duration) for kind, duration, seed in DEFAULT_CASES]


def test_identified_parameters_are_recovered_within_their_intervals(default_rows):
    hits = [covered for r in default_rows for covered in r["covered"].values()]
    assert len(hits) >= 10
    assert sum(hits) / len(hits) >= 0.9, fit_rates.table(default_rows)


def test_held_out_boost_is_predicted_near_the_noise_floor(default_rows):
    for r in default_rows:
        assert r["heldout_over_floor"] <= 1.2, r
        assert r["heldout"] < 0.2 * r["nominal_heldout"], r
        assert r["heldout"] <= r["baseline_heldout"], r


def test_a_pull_does_not_claim_the_intake_volume(default_rows):
    assert not any("intake_volume" in r["covered"] for r in default_rows if r["kind"] == "pull")


@pytest.mark.slow
@sweeps.cases_of("duration_s, kind, seed", [(duration, kind, seed) for duration in SWEEP_LENGTHS_S
                                            for kind in ("pull", "steps") for seed in SWEEP_SEEDS], "coverage")
def test_coverage_over_seeds_per_generator_and_length(sweep, duration_s, kind, seed):
    r = json.loads(json.dumps(fit_rates.row(seed, kind, duration_s), default=lambda v: v.item()))  # numpy scalars
    missed = [f"{kind} {duration_s:g} s seed {seed}: {name} outside its interval"
              for name, covered in r["covered"].items() if not covered]
    sweep.record({"covered": sum(r["covered"].values()), "fitted": len(r["covered"])}, missed, row=r)
