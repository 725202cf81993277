"""IMC-PID gains for the second-order model of eq. 3.2 (thesis eq. 3.3, appendix B.1) and the derivative filter.

With ``Q = G⁻¹/(λs + 1)`` the IMC controller ``F = Q/(1 − QG)`` is the ideal PID
``(T²s² + 2Tζs + 1)/(λKs)``. A dead time θ is handled the usual way: ``e^{−θs} ≈ 1 − θs`` in
``1 − QG`` turns ``λ`` into ``λ + θ`` (θ = 0 gives eq. 3.3 exactly).

The derivative filter of eq. 3.4 has time constant ``Tf = Td/N_d`` with ``Td = Kd/Kp = T/(2ζ)``
and ``N_d = 10`` (Åström & Hägglund: 8–20): the filtered derivative follows the process up to ten
times past its corner ``1/Td``, while its high-frequency gain is capped at ``Kd/Tf = 10·Kp`` so
sensor noise and the exhaust pulsation are amplified no more than ten times the proportional
part. ``Tf`` is at least two controller samples so eq. 3.4 stays a filter, not a difference.
"""

from dataclasses import dataclass

DERIVATIVE_RATIO = 10.0
"""N_d: derivative time over filter time constant."""


@dataclass(frozen=True)
class PidGains:
    """Parallel-form PID gains: Kp (%/kPa), Ki (%/(kPa·s)), Kd (%·s/kPa) and the filter time Tf (s)."""

    Kp: float
    Ki: float
    Kd: float
    Tf: float


def imc_gains(K, zeta, T_s, lam_s, delay_s=0.0):
    """Eq. 3.3: ``Kp = 2Tζ/(λK)``, ``Ki = 1/(λK)``, ``Kd = T²/(λK)`` with λ → λ + dead time; K in kPa/%."""
    if K <= 0 or zeta <= 0 or T_s <= 0 or lam_s <= 0 or delay_s < 0:
        raise ValueError(f"IMC needs K, zeta, T, lambda > 0 and delay >= 0, got K={K}, zeta={zeta}, T={T_s}, "
                         f"lambda={lam_s}, delay={delay_s}")
    scale = 1.0 / ((lam_s + delay_s) * K)
    return 2.0 * T_s * zeta * scale, scale, T_s * T_s * scale


def derivative_filter(zeta, T_s, Ts_s):
    """Derivative filter time constant Tf (s) of eq. 3.4: ``T/(2ζ)/N_d``, at least two samples ``Ts_s``."""
    return max(T_s / (2.0 * zeta) / DERIVATIVE_RATIO, 2.0 * Ts_s)


def design(K, zeta, T_s, lam_s, Ts_s, *, delay_s=0.0) -> PidGains:
    """IMC-PID gains and derivative filter for one identified model (K kPa/%, T and delays in s)."""
    Kp, Ki, Kd = imc_gains(K, zeta, T_s, lam_s, delay_s)
    return PidGains(Kp, Ki, Kd, derivative_filter(zeta, T_s, Ts_s))
