"""The comparison figure: x(t) of simulation, theory and experiment (mean ± std), and the
simulated and experimental traces through the same rheology panels of
:mod:`frontrheo.report` (v(x), τ_w against γ̇, η(x)), side by side."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .report import plot_flow_curve, plot_velocity, plot_viscosity  # noqa: E402


def compare_figure(comp, path: str | Path) -> Path:
    """Write the figure of a :class:`frontrheo.compare.Comparison` to ``path`` (PNG)."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), constrained_layout=True)
    ax_x, ax_v, ax_tau, ax_eta = axes.ravel()
    sim = comp.sim_front
    t_end = sim["t_s"].iloc[-1]
    if comp.exp_front is not None and len(comp.exp_front):
        t_end = max(t_end, comp.exp_front["t_s"].iloc[-1])
        e = comp.exp_front.iloc[::max(len(comp.exp_front) // 40, 1)]
        ax_x.errorbar(e["t_s"] * 1e3, e["x_mm"], yerr=np.nan_to_num(e["x_std_mm"].to_numpy(float)), fmt="o", ms=3,
                      color="C1", capsize=2, label=f"experiment (N = {int(e['n_replicates'].iloc[0])}, mean ± std)")
    tt = np.linspace(comp.run.t0_s, t_end, 300)
    ax_x.plot(tt * 1e3, comp.theory(tt) * 1e3, "k--", lw=1, label="theory")
    ax_x.plot(sim["t_s"] * 1e3, sim["x_sim_mm"], "-", color="C0", lw=1.5, label=f"simulation ({comp.run.generator})")
    ax_x.set(xlabel="t [ms]", ylabel="x from inlet [mm]", title="front position")
    ax_x.legend(fontsize=8)
    panels = [(plot_velocity, ax_v), (plot_flow_curve, ax_tau), (plot_viscosity, ax_eta)]
    for plot, ax in panels:
        plot(ax, comp.sim, label="simulation", color="C0", model=False)
        for k, (name, rh) in enumerate(comp.exp.items()):
            plot(ax, rh, label=f"exp {name}", color=f"C{k + 1}", model=False)
    xx, uu = theory_velocity(comp, tt)
    ax_v.plot(xx * 1e3, uu * 1e3, "k--", lw=1, label="theory")
    ax_v.legend(fontsize=8)
    rows = [f"{p['pair']}: MSE = {_fmt(p['mse_mm2'])} mm², R² = {_fmt(p['r_squared'], '.6f')}"
            for _, p in comp.pairs.iterrows()]
    fig.suptitle(f"{Path(str(comp.run.source)).name}: " + "; ".join(rows), fontsize=10)
    fig.savefig(path, dpi=90, format="png")
    plt.close(fig)
    return Path(path)


def theory_velocity(comp, t) -> tuple[np.ndarray, np.ndarray]:
    """The theory's front x [m] and velocity U = dx/dt [m/s] at the times ``t`` [s], from the
    same x(t) as the front panel's (:meth:`Comparison.theory`), so that a run that carries
    inertia shows the front accelerating from rest, not the quasi-steady velocity."""
    t = np.linspace(float(np.min(t)), float(np.max(t)), max(len(t), 1000))
    x = comp.theory(t)
    return x, np.gradient(x, t)


def _fmt(v, spec: str = ".3g") -> str:
    return "–" if v is None or v != v else format(v, spec)
