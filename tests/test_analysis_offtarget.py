"""Feedforward corrections from pulls whose ECU does not hold its target: the needed duty through the plant's gain."""

import types

import numpy as np
import offtarget
import pytest
import sweeps
import synthetic
from test_analysis_hidden import check_seed, pull_seed

from ecuboost.analysis import extend, loading, steady
from ecuboost.analysis.effects.feedforward import NO_STEADY_SAMPLE
from ecuboost.analysis.feedforward import FeedforwardModel, grid_weights
from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.cli import main
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters
from oracles import ORACLES


def test_steady_map_inverse_and_needed_duty_hand_worked():
    # two speeds; boost rises 1 kPa per % at 3000 rpm and 2 kPa per % at 4000 rpm, flat above 20 % (wastegate shut)
    m = steady.SteadyMap(np.array([3000.0, 4000.0]), np.array([0.0, 10.0, 20.0, 30.0]),
                         np.array([[100.0, 110.0, 120.0, 120.0], [100.0, 120.0, 140.0, 140.0]]))
    # at 3500 rpm the rows average: 0, 15, 30, 30 kPa above 100
    assert m.boost([3500.0], [5.0])[0] == pytest.approx(107.5)
    assert m.duty_for([3500.0], [122.5])[0] == pytest.approx(15.0)
    assert np.isnan(m.duty_for([3500.0], [131.0])[0])  # beyond the wastegate's reach
    duty, gain = steady.needed_duty(m, np.array([4000.0, 4000.0, 3000.0]), np.array([5.0, 5.0, 15.0]),
                                    np.array([6.0, 0.0, 10.0]))
    # 4000 rpm: 6 kPa at 2 kPa/% is 3 % more duty; no error: the slope; 3000 rpm, 115 + 10 kPa: beyond the reach
    assert duty[0] == pytest.approx(8.0) and gain[0] == pytest.approx(2.0)
    assert duty[1] == pytest.approx(5.0) and gain[1] == pytest.approx(2.0)
    assert np.isnan(duty[2]) and np.isnan(gain[2])


def test_the_needed_duty_moves_the_plant_s_steady_boost_by_the_error():
    params = load_plant_parameters()
    m = steady.steady_map(params, np.array([3500.0, 4000.0, 4500.0]), 0.0, 100.0, 100.0, 101.3, 298.0)
    N, duty, error = np.array([4000.0, 4250.0]), np.array([35.0, 30.0]), np.array([5.0, -4.0])
    needed, _ = steady.needed_duty(m, N, duty, error)
    for k in range(2):
        # the plant held at each duty for 8 s (an own simulation, not the map's staircase)
        held = [synthetic.steady_boost(params, float(N[k]), float(d)) for d in (duty[k], needed[k])]
        assert held[1] - held[0] == pytest.approx(error[k], abs=0.4)


def test_interpolation_error_of_a_quadratic_row_hand_worked():
    # one speed, boost = 100 + 0.05 duty^2 on a 10 % grid: linear interpolation at 15 % gives 100 + (5 + 20) / 2
    # = 112.5 against the true 111.25; the second difference is 0.05 * 200 = 10 kPa, -0.25 / 2 * 10 = -1.25 kPa
    duty = np.array([0.0, 10.0, 20.0, 30.0])
    m = steady.SteadyMap(np.array([3000.0]), duty, (100.0 + 0.05 * duty ** 2)[None, :])
    assert steady.interpolation_error(m, [3000.0], [15.0])[0] == pytest.approx(111.25 - 112.5)
    assert steady.interpolation_error(m, [3000.0], [20.0])[0] == pytest.approx(0.0)  # on a grid point


class Columns(dict):
    """Named columns of one length, as the analysed data."""

    def __len__(self):
        """Samples per column."""
        return len(next(iter(self.values())))


def test_curvature_between_rows_where_a_neighbouring_column_is_beyond_reach_hand_worked():
    # boost 1 kPa/% at 3000 rpm (shut at 120 kPa), 2 kPa/% at 4000 rpm; at 3500 rpm the rows average
    m = steady.SteadyMap(np.array([3000.0, 4000.0]), np.array([0.0, 10.0, 20.0, 30.0]),
                         np.array([[100.0, 110.0, 120.0, 120.0], [100.0, 120.0, 140.0, 140.0]]))
    N_axis, p_ref_axis = np.array([3000.0, 4000.0]), np.array([115.0, 135.0])  # 135 kPa beyond 3000 rpm's reach
    N, p_ref = np.array([3500.0]), np.array([115.0])
    sub = types.SimpleNamespace(data=Columns(N=N, p_ref=p_ref), N_axis=N_axis, p_ref_axis=p_ref_axis, steady_boost=m)
    sub.nodes, sub.weights = grid_weights(N, p_ref, N_axis, p_ref_axis)
    # the need at 3500 rpm is 10 % (115 on 100, 115, 130 kPa); the nodes' bilinear value (15 + 7.5) / 2 = 11.25 %:
    # the 135 kPa column weighs 0 and its NaN does not count
    assert FeedforwardModel.model_curvature(sub, np.array([0]))[0] == pytest.approx(10.0 - 11.25)


def test_record_scale_finds_a_duty_share_off_by_ten_percent_and_leaves_a_transient_out():
    # the record's boost rises 10 % more over the open-wastegate boost than the model's, plus 2 kPa, on 0.5 s blocks
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 10.0, 0.05)
    open_kPa = np.full(t.size, 120.0)
    model = open_kPa + 40.0 + 2.0 * t  # the duty's share rises from 40 to 60 kPa over the record
    measured = model + 0.1 * (model - open_kPa) + 2.0 + rng.normal(0.0, 0.1, t.size)
    measured[t < 0.5] -= 5.0  # a transient at the start the model does not follow
    scale, se = steady.record_scale(t, measured, model, open_kPa, 0.5)
    assert scale == pytest.approx(0.1, abs=3.0 * se) and se < 0.01
    assert steady.record_scale(t, measured, open_kPa + 50.0, open_kPa, 0.5) == (0.0, np.inf)  # no spread: untold


class BinStub:
    """The parts of a feedforward submodel bin_fit reads: one node, 20 Hz, every sample valid."""

    def __init__(self, u_fb, gain_sd):
        self.N_axis, self.p_ref_axis = np.array([4000.0]), np.array([170.0])
        self.bins, self.needed, self.share = np.zeros(u_fb.size, int), np.zeros(u_fb.size), gain_sd
        self.data = type("Data", (dict,), {"fs_hz": 20.0, "valid": np.ones(u_fb.size, bool)})(u_fb=u_fb)

    def response(self, shift_pct):
        """The map's error shows in full (off target)."""
        return np.ones(self.bins.size)

    def gain_sd(self, rows):
        """The gain's standard deviation (% duty) per sample."""
        return self.share[rows]


def test_a_far_off_stretch_weighs_by_what_it_tells():
    from ecuboost.analysis.effects.feedforward import bin_fit

    # 40 samples near target say 3 % (+-0.2 alternating); 40 far off say 5 %, their gain's share 2 % duty each
    near, far = np.tile([2.8, 3.2], 20), np.full(40, 5.0)
    sub = BinStub(np.r_[near, far], np.r_[np.zeros(40), np.full(40, 2.0)])
    correction, ci, seconds = bin_fit(sub, np.ones(80, bool))
    # the near ones decide: their spread (0.04 %^2) is far below the far ones' 4 %^2, so the far ones weigh ~1/100
    assert abs(correction[0] - 3.0) < 0.05
    unweighted = 1.96 * np.sqrt((20 * 1.2 ** 2 + 20 * 0.8 ** 2 + 40 * 1.0 ** 2) / 79 * 10.0 / 80)  # about 4 %
    assert 1.96 * 2.0 * 0.01 < ci[0] < unweighted / 2.0
    assert seconds[0] == pytest.approx(4.0)


@pytest.mark.parametrize("seed, kind", [(0, "limited"), (1, "weak"), (11, "frozen")])
def test_an_ecu_sitting_off_target_gives_the_correction_per_speed(seed, kind):
    cols, truth, cal = offtarget.generate_offtarget(seed, kind=kind)
    assert set(cols) == set(synthetic.ECU_COLUMNS)
    error = cols["p_ref"] - cols["p_ic"]
    assert np.median(np.abs(error[cols["t"] > 3.0])) >= 2.5  # the ECU does not hold its target
    analysis = extend.analyse(loading.prepare(cols, f"{kind} pull"), calibration=cal)
    (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
    assert f.supported and f.evidence["path"] == "off target"
    assert ORACLES["feedforward_error"].matches(truth["feedforward_error"], f.parameters, 10.0), f.parameters
    hidden = truth["feedforward_error"]["correction_pct"]
    for b in f.parameters["bins"]:
        if b["supported"]:  # the interval holds the statistical and the gain's uncertainty
            assert abs(b["correction_pct"] - hidden[b["N_rpm"]]) <= b["ci95_pct"] + 0.5
    assert all(g > 0.1 for g in f.evidence["gain_kPa_per_pct"].values())


def test_an_ecu_holding_its_target_but_not_running_the_calibration_s_controller_is_read_from_its_steady_samples():
    # a frozen integrator that still holds target after the spool: the calibration's controller on the model settles
    # otherwise near the spool's end (+7 % found at 3500 rpm for +4.8 % hidden when its share was subtracted)
    cols, truth, cal = offtarget.generate_offtarget(214, kind="frozen")
    analysis = extend.analyse(loading.prepare(cols, "frozen pull on target"), calibration=cal)
    sub = analysis.submodels["feedforward"]
    (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
    assert f.evidence["path"] == "on target" and f.supported
    assert ORACLES["feedforward_error"].matches(truth["feedforward_error"], f.parameters, 10.0), f.parameters
    loop_nodes = set(sub.bins[sub.looped])
    for b in f.parameters["bins"]:
        node = list(sub.N_axis).index(b["N_rpm"]) * sub.p_ref_axis.size + list(sub.p_ref_axis).index(b["p_ref_kPa"])
        assert not (b["supported"] and node in loop_nodes)  # every named correction from the steady samples


def test_right_after_the_spool_a_node_short_of_steady_samples_takes_the_calibration_s_loop():
    # the calibration's own controller (generate_pull): at 3500 rpm the record holds target within the 1 s after
    # the spool that the steady samples leave out; there the share the model's loop needs is subtracted
    cols, truth, cal = pull_seed(902)
    analysis = extend.analyse(loading.prepare(cols, "pull"), calibration=cal)
    sub = analysis.submodels["feedforward"]
    (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
    assert f.evidence["closed_loop_nodes"] == ["3500 rpm, 180 kPa"]
    assert f.evidence["needed_share"]["source"].startswith("the model's closed loop")
    assert np.all(sub.on_target()[sub.looped]) and not np.any(sub.looped & sub.spooling())
    assert f.supported and ORACLES["feedforward_error"].matches(truth["feedforward_error"], f.parameters, 10.0)


def test_nothing_is_claimed_in_the_spool():
    cols, truth, cal = offtarget.generate_offtarget(0, kind="limited")
    analysis = extend.analyse(loading.prepare(cols, "pull"), calibration=cal)
    sub = analysis.submodels["feedforward"]
    (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
    assert not np.any(sub.usable & sub.spooling())
    spool_end = max((p["t_end_s"] for p in f.evidence["spool_phases_at_cap"]), default=-np.inf)
    assert not np.any(sub.usable & (sub.data["t"] <= spool_end + sub.AFTER_SPOOL_S))
    spool_nodes = set(sub.bins[sub.data.valid & sub.spooling()]) - set(sub.bins[sub.usable])
    shown = {(b["N_rpm"], b["p_ref_kPa"]): b for b in f.parameters["bins"]}
    for node in spool_nodes:  # a node the pull reached only while spooling says so
        i, j = divmod(int(node), sub.p_ref_axis.size)
        b = shown[(float(sub.N_axis[i]), float(sub.p_ref_axis[j]))]
        assert not b["supported"] and b["note"] == NO_STEADY_SAMPLE


def offtarget_limited(seed, n_effects=None):
    """Pull under an ECU whose integrator is bounded (ME7's KFLDIMX)."""
    return offtarget.generate_offtarget(seed, kind="limited", n_effects=n_effects)


def offtarget_frozen(seed, n_effects=None):
    """Pull under an ECU whose integrator is frozen over part of the pull."""
    return offtarget.generate_offtarget(seed, kind="frozen", n_effects=n_effects)


def offtarget_weak(seed, n_effects=None):
    """Pull under an ECU whose integrator is too weak to catch up."""
    return offtarget.generate_offtarget(seed, kind="weak", n_effects=n_effects)


@pytest.mark.slow
@pytest.mark.parametrize("generator", [offtarget_limited, offtarget_frozen,
                                       offtarget_weak])
@sweeps.seeds(range(200, 220), range(300, 307))
def test_off_target_pulls_many_seeds(sweep, generator, seed, n_effects):
    check_seed(sweep, seed, n_effects, generator)


def test_the_command_says_off_target_and_writes_the_corrections(tmp_path, capsys):
    cols, truth, cal = offtarget.generate_offtarget(1, kind="weak")
    data, cal_in, cal_out = tmp_path / "pull.csv", tmp_path / "ecu.toml", tmp_path / "corrected.toml"
    write_measured(data, cols)
    write_calibration(cal, cal_in)
    assert main(["analyze", str(data), "--cal", str(cal_in), "--cal-out", str(cal_out)]) == 0
    out = capsys.readouterr().out
    assert "feedforward: off target" in out and "the shipped plant" in out
    added = np.array(load_calibration(cal_out).ff_duty) - np.array(cal.ff_duty)
    hidden = truth["feedforward_error"]["correction_pct"]
    for N in truth["feedforward_error"]["covered_rpm"]:
        i = list(cal.ff_N).index(N)
        changed = added[i][np.abs(added[i]) > 0.01]
        assert changed.size == 1 and abs(changed[0] - hidden[N]) <= offtarget.TOLERANCE_PCT
