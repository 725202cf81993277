"""Hand-made verification rows for the tune's rules and studies: a StepRow with defaults for the fields a test leaves out."""

from ecuboost.tuning.verify import NOMINAL, StepRow


def step_row(plant=NOMINAL, N_rpm=3000.0, direction="up", repetition=1, ff_error=0.0, overshoot_kPa=0.0, rise_s=0.3,
             settling_s=1.0, oscillating=False, iae_kPa_s=0.0, r0_kPa=140.0, r1_kPa=170.0) -> StepRow:
    """A StepRow of the given fields (speed rpm, kPa, s); the steady error and the tail span 0 kPa."""
    return StepRow(overshoot_kPa=overshoot_kPa, rise_s=rise_s, settling_s=settling_s, steady_error_kPa=0.0,
                   tail_ptp_kPa=0.0, iae_kPa_s=iae_kPa_s, oscillating=oscillating, plant=plant, N_rpm=N_rpm,
                   r0_kPa=r0_kPa, r1_kPa=r1_kPa, ff_error=ff_error, direction=direction, repetition=repetition)
