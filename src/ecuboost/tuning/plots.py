"""The tune report's figures: duty steps with their models, closed-loop steps."""

from ecuboost.atomicfile import save_figure


def plot_steps(result, path):
    """PNG of one speed's duty steps with their models."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(result.steps), figsize=(5 * len(result.steps), 3.2), squeeze=False)
    for ax, data in zip(axes[0], result.steps):
        ax.plot(data["t"], data["p_ic"], ".", ms=2, label="measured p_ic")
        match = [r for r in result.identified if r.u0_pct == data["wg_dc"][0] and r.u1_pct == data["wg_dc"][-1]]
        if match:
            r = match[0]
            ax.plot(data["t"], r.response(data["t"]), "-", lw=1.2,
                    label=f"K={r.K:.3g} ζ={r.zeta:.3g} T={r.T:.3g} s θ={r.delay_s:.3g} s")
        ax.set_title(data.source, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("p_ic [kPa]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)


def plot_closed_loop(traces, path):
    """PNG of closed-loop steps {N rpm: columns t s, p_ref, p_ic kPa, wg_dc %}, a panel per speed."""
    import matplotlib.pyplot as plt

    cols = 4
    rows = (len(traces) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.flat[len(traces):]:
        ax.axis("off")
    for ax, (N_rpm, run) in zip(axes.flat, traces.items()):
        ax.plot(run["t"], run["p_ref"], "k--", lw=1, label="p_ref")
        ax.plot(run["t"], run["p_ic"], lw=1.2, label="p_ic")
        ax2 = ax.twinx()
        ax2.plot(run["t"], run["wg_dc"], color="tab:gray", lw=0.8)
        ax2.set_ylim(0, 100)
        ax2.set_ylabel("duty [%]", fontsize=7)
        ax.set_title(f"{N_rpm:.0f} rpm", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("kPa")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)
