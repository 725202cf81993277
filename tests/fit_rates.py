"""Recovery rates of the hidden-engine fits: per parameter, generator and record length (printed by the slow sweep)."""

import numpy as np

from ecuboost.analysis.loading import prepare
from ecuboost.fit import drive as driving
from ecuboost.fit import parameters
from ecuboost.fit.pipeline import fit_records
from ecuboost.plant import load_plant_parameters

import hidden_engine


def fit_hidden(seed, kind, duration_s):
    """(FitResult, hidden {coordinate: z}, logged noise kPa) of one seeded hidden-engine record."""
    cols, z, noise = hidden_engine.record(seed, kind, duration_s=duration_s)
    return fit_records(prepare(cols, f"{kind} {seed}"), load_plant_parameters()), z, noise


def noise_floor(result, hidden):
    """RMS (kPa) of the hidden engine's own simulation against the logged p_ic on the held-out samples: the logged
    noise plus what the sparse log's inputs cannot say (when between two samples the duty moved)."""
    data = result.data
    whole = driving.Drive(data, result.base, driving.record_segments(data), ("p_ic",))
    rows = whole.judged() & result.scheme.heldout
    truth = whole.simulate(np.array([hidden.get(name, 0.0) for name in parameters.NAMES]))["p_ic"]
    return float(np.sqrt(np.mean((truth[rows] - data["p_ic"][rows]) ** 2)))


def outcomes(result, hidden):
    """{coordinate: covered} of every fitted coordinate: the hidden value (0 if not hidden) inside its 95 % interval."""
    e = result.estimate
    half = 1.959964 * e.std()
    return {parameters.NAMES[i]: bool(abs(e.z[i] - hidden.get(parameters.NAMES[i], 0.0)) <= h)
            for i, h in zip(e.selected, half)}


def table(rows):
    """Lines 'generator length parameter: covered/fitted (rate)' and held-out p_ic over noise per generator/length."""
    lines = []
    for key in sorted({(r["kind"], r["duration_s"]) for r in rows}):
        group = [r for r in rows if (r["kind"], r["duration_s"]) == key]
        for name in parameters.NAMES:
            hits = [r["covered"][name] for r in group if name in r["covered"]]
            if hits:
                lines.append(f"{key[0]} {key[1]:g} s {name}: {sum(hits)}/{len(hits)} covered "
                             f"({100 * np.mean(hits):.0f} %), fitted in {len(hits)}/{len(group)}")
        ratio = np.array([r["heldout_over_floor"] for r in group])
        better = np.mean([r["heldout"] <= r["baseline_heldout"] for r in group])
        lines.append(f"{key[0]} {key[1]:g} s: held-out p_ic RMS / noise floor median {np.median(ratio):.2f}, "
                     f"within 1.2x in {np.sum(ratio <= 1.2)}/{ratio.size}; no worse than the baseline in "
                     f"{100 * better:.0f} %; fit seconds median {np.median([r['seconds'] for r in group]):.1f}")
    return lines


def row(seed, kind, duration_s):
    """One sweep row: coverage per fitted coordinate, held-out p_ic over the noise, seconds, convergence."""
    result, hidden, noise = fit_hidden(seed, kind, duration_s)
    held = result.figures["p_ic"]["fit_heldout"]["rms"]
    floor = noise_floor(result, hidden)
    return {"seed": seed, "kind": kind, "duration_s": duration_s, "covered": outcomes(result, hidden),
            "heldout_over_noise": held / noise, "heldout_over_floor": held / floor, "floor_kPa": floor,
            "noise_kPa": noise, "seconds": result.seconds, "converged": result.estimate.converged,
            "baseline_heldout": result.figures["p_ic"]["baseline_heldout"]["rms"], "heldout": held,
            "nominal_heldout": result.figures["p_ic"]["nominal_heldout"]["rms"]}
