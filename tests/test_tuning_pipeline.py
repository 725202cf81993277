"""The per-speed tune on a rig with a known Hammerstein plant: static duty map, then K/(T²s²+2Tζs+1) with delay."""

import numpy as np
import pytest
from scipy import signal

from ecuboost.calibration import Calibration
from ecuboost.tuning import pipeline
from ecuboost.tuning.identify import Identification

from calibrations import controller_calibration


class KnownRig:
    """Boost = 100 kPa + K·x, x the second-order response (ZOH-exact, delayed) to clip(duty − 10, 0, 80) %."""

    def __init__(self, K, zeta, T, delay_s, dt=0.01):
        A, B, C, D, _ = signal.cont2discrete(signal.tf2ss([1.0], [T * T, 2 * T * zeta, 1.0]), dt, method="zoh")
        self.A, self.B, self.C, self.D = A, B[:, 0], C[0], D[0, 0]
        self.K, self.dt, self.x, self.n = K, dt, np.zeros(2), 0
        self.queue = [0.0] * int(round(delay_s / dt))

    def _step(self, duty):
        """Advance one dt; return the boost (kPa) after the step."""
        self.n += 1
        self.queue.append(min(max(duty - 10.0, 0.0), 80.0))
        v = self.queue.pop(0)
        self.x = self.A @ self.x + self.B * v
        return 100.0 + self.K * float(self.C @ self.x + self.D * v)

    def record(self, duty, N, duration_s, rate_hz=100.0):
        assert rate_hz == 1.0 / self.dt
        p = np.array([self._step(duty) for _ in range(int(round(duration_s / self.dt)))])
        return (self.n - len(p) + 1 + np.arange(len(p))) * self.dt, p


@pytest.mark.parametrize("K, zeta, T, delay", [(1.5, 0.6, 0.3, 0.05), (0.8, 1.0, 0.5, 0.1), (2.5, 0.35, 0.2, 0.0)])
def test_tune_speed_recovers_the_known_plant(K, zeta, T, delay):
    result = pipeline.tune_speed(KnownRig(K, zeta, T, delay), 3000.0)
    assert len(result.identified) == 2 and not result.rejected
    assert result.model["K"] == pytest.approx(K, rel=1e-3)
    assert result.model["zeta"] == pytest.approx(zeta, rel=1e-2)
    assert result.model["T"] == pytest.approx(T, rel=1e-2)
    assert abs(result.model["delay_s"] - delay) < 0.01
    # the steady-state sweep inverts the static map: duty = 10 + (p - 100)/K inside the active region
    p = np.array([110.0, 130.0, 150.0])
    duty = pipeline.feedforward.duty_for_boost(result.duties_pct, result.boost_kPa, p)
    assert duty == pytest.approx(10.0 + (p - 100.0) / K, abs=0.05)
    assert result.active_pct[0] == pytest.approx(10.0 + 0.03 * 80, abs=0.1)
    # the reference step spans STEP_KPA around the middle of the boost range, inside it
    assert result.r1_kPa - result.r0_kPa == pytest.approx(min(pipeline.STEP_KPA, 0.6 * 0.94 * 80 * K), abs=0.2)
    assert result.r0_kPa + result.r1_kPa == pytest.approx(2 * (100 + 40 * K), abs=0.2)


def _ident(K, zeta, T, delay):
    """An Identification with only the model fields meaningful."""
    return Identification(K, zeta, T, delay, {}, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def test_combine_averages_denominator_coefficients():
    model = pipeline.combine([_ident(1.0, 0.5, 0.2, 0.1), _ident(2.0, 1.0, 0.4, 0.2)])
    # T^2 = (0.04 + 0.16)/2, 2 T zeta = (0.2 + 0.8)/2
    assert model["T"] == pytest.approx(0.1 ** 0.5)
    assert model["zeta"] == pytest.approx(0.5 / (2 * 0.1 ** 0.5))
    assert model["K"] == pytest.approx(1.5) and model["delay_s"] == pytest.approx(0.15)


def test_calibration_dict_loads_and_holds_the_designed_gains():
    results = [pipeline.tune_speed(KnownRig(K, 0.7, 0.3, 0.05), N) for N, K in ((2500.0, 1.0), (4000.0, 2.0))]
    schedule = {"e1": 5.0, "e2": 15.0, "kp_beta": 2.0}
    d = pipeline.calibration_dict(controller_calibration(), results, 1.3, schedule, "test")
    cal = Calibration.from_dict(d, "test")
    assert cal.Kp.N == (2500.0, 4000.0)
    m = results[1].model
    assert cal.Ki.value[1] == pytest.approx(1 / ((1.3 + m["delay_s"]) * m["K"]))
    assert cal.Kp.value[1] == pytest.approx(2 * m["T"] * m["zeta"] / ((1.3 + m["delay_s"]) * m["K"]))
    assert (cal.e1, cal.e2, cal.kp_beta) == (5.0, 15.0, 2.0)
    assert cal.ff_N == (2500.0, 4000.0)
    # feedforward row at 4000 rpm: p_ref 160 kPa needs duty 10 + 60/2 = 40 %
    column = cal.ff_p_ref.index(160.0)
    assert cal.ff_duty[1][column] == pytest.approx(40.0, abs=0.1)
