"""IMC-PID gains for eq. 3.2's model (thesis eq. 3.3, appendix B.1) and the derivative filter (eq. 3.4).

``Q = G⁻¹/(λs + 1)`` gives the ideal PID ``F = Q/(1 − QG) = (T²s² + 2Tζs + 1)/(λKs)``; a dead time θ,
``e^{−θs} ≈ 1 − θs``, turns λ into λ + θ. ``Tf = Td/N_d``, ``Td = T/(2ζ)``, N_d = 10 (Åström & Hägglund:
8–20) caps the derivative's noise gain at 10·Kp; Tf is at least two samples.
"""

from dataclasses import dataclass

DERIVATIVE_RATIO = 10.0
"""N_d: derivative time over filter time constant."""


@dataclass(frozen=True)
class PidGains:
    """Parallel PID: Kp (%/kPa), Ki (%/(kPa·s)), Kd (%·s/kPa), filter Tf (s)."""

    Kp: float
    Ki: float
    Kd: float
    Tf: float


def imc_gains(K, zeta, T_s, lam_s, delay_s=0.0):
    """Eq. 3.3: ``Kp = 2Tζ/(λK)``, ``Ki = 1/(λK)``, ``Kd = T²/(λK)``, λ → λ + dead time; K in kPa/%."""
    if K <= 0 or zeta <= 0 or T_s <= 0 or lam_s <= 0 or delay_s < 0:
        raise ValueError(f"IMC needs K, zeta, T, lambda > 0 and delay >= 0, got K={K}, zeta={zeta}, T={T_s}, "
                         f"lambda={lam_s}, delay={delay_s}")
    scale = 1.0 / ((lam_s + delay_s) * K)
    return 2.0 * T_s * zeta * scale, scale, T_s * T_s * scale


def derivative_filter(zeta, T_s, Ts_s):
    """Eq. 3.4's Tf = T/(2ζ)/N_d (s), at least two samples ``Ts_s``."""
    return max(T_s / (2.0 * zeta) / DERIVATIVE_RATIO, 2.0 * Ts_s)


def design(K, zeta, T_s, lam_s, Ts_s, *, delay_s=0.0) -> PidGains:
    """Gains and filter of one model (K kPa/%, T and delays s)."""
    Kp, Ki, Kd = imc_gains(K, zeta, T_s, lam_s, delay_s)
    return PidGains(Kp, Ki, Kd, derivative_filter(zeta, T_s, Ts_s))
