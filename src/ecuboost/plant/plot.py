"""Plot of a simulated run: boost, reference, duty and wastegate position over time."""

import numpy as np

from ecuboost.atomicfile import save_figure


def plot_run(columns, path, title=""):
    """PNG at ``path``: p_ic/p_ref (kPa), wg_dc and wg_pos (%) over t (s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(columns["t"])
    fig, (ax_p, ax_u) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    ax_p.plot(t, columns["p_ic"], label="p_ic")
    if "p_ref" in columns:
        ax_p.plot(t, columns["p_ref"], "--", label="p_ref")
    ax_p.set_ylabel("pressure [kPa]")
    ax_p.legend(loc="best")
    ax_p.set_title(title)
    ax_u.plot(t, columns["wg_dc"], label="wg_dc")
    ax_u.plot(t, columns["wg_pos"], label="wg_pos")
    ax_u.set_ylabel("[%]")
    ax_u.set_xlabel("t [s]")
    ax_u.legend(loc="best")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
