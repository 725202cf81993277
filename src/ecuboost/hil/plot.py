"""The bench run plot: boost and reference, duty and its parts, engine speed and ECU mode.

Quantities the bus does not carry are left out; matplotlib is imported only to draw (slow first import).
"""

import numpy as np

from ecuboost.atomicfile import save_figure


def plot_run(columns, path, title="") -> None:
    """Draw p_ref/p_ic (kPa), duty and its parts (%), N (rpm) and ECU mode over t (s) into PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(columns["t"])
    fig, (ax_p, ax_u, ax_n) = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    ax_p.plot(t, columns["p_ref"], "k--", label="p_ref")
    ax_p.plot(t, columns["p_ic"], label="p_ic")
    ax_p.set_ylabel("pressure [kPa]")
    ax_p.legend(loc="best")
    ax_u.plot(t, columns["wg_dc"], label="wg_dc")
    for name in ("u_ff", "P", "I", "D"):
        if name in columns:
            ax_u.plot(t, columns[name], lw=0.8, label=name)
    ax_u.set_ylabel("duty [%]")
    ax_u.legend(loc="best", ncol=5)
    ax_n.plot(t, columns["N"], label="N")
    ax_n.set_ylabel("engine speed [rpm]")
    if "ecu_mode" in columns:
        ax_m = ax_n.twinx()
        ax_m.step(t, columns["ecu_mode"], "r", where="post", lw=0.8, label="ECU mode")
        ax_m.set_yticks([0, 1, 2, 3], ["init", "closed", "fail-safe", "stop"])
    ax_n.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
