"""The report figure of an analysis: a tracked frame to check by eye, x(t) with the model,
v(x), τ_w against γ̇ with the fit, and η along the channel.

The panel functions take an axis and a :class:`~frontrheo.analysis.Rheology`, so the
batch and comparison figures reuse them.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FormatStrFormatter  # noqa: E402

from .analysis import Analysis, Rheology  # noqa: E402
from .rheology import apparent_shear_rate, rabinowitsch_mooney  # noqa: E402
from .decimals import fixed  # noqa: E402


def _model_params(rh: Rheology):
    """(K, n) of the chosen model, or None."""
    fit = rh.model_fit
    if fit is None or fit.failed:
        return None
    if rh.fluid == "newtonian":
        return fit.params["eta"], 1.0
    return fit.params["K"], fit.params["n"]


def _no_stress(ax, seg, what: str) -> bool:
    """Say so on the axis when there are no stresses to plot (no pressure, no segments)."""
    if "tau_w_Pa" in seg and len(seg):
        return False
    why = "needs the inlet pressure" if "tau_w_Pa" not in seg else "needs a full segment"
    ax.text(0.5, 0.5, f"{what} {why}", ha="center", va="center", transform=ax.transAxes)
    return True


def _legend(ax, **kwargs) -> None:
    """A legend of the labelled artists, none where nothing was drawn with a label (a panel
    whose fit failed and that has no points: Matplotlib would warn)."""
    if ax.get_legend_handles_labels()[1]:
        ax.legend(**kwargs)


def plot_front(ax, rh: Rheology, label: str = "tracked", color="C0", model: bool = True):
    tr = rh.trace
    every = max(len(tr) // 400, 1)  # a long recording: every k-th position (error bars cost drawing time)
    ax.errorbar(tr.t[::every] * 1e3, tr.x[::every] * 1e3, yerr=tr.x_err[::every] * 1e3, fmt=".", ms=3,
                color=color, label=label if every == 1 else f"{label} (every {every}th)", zorder=2)
    fit = rh.model_fit or rh.fits.get("exponent")
    if model and fit is not None and not fit.failed:
        tt = np.linspace(tr.t[0], tr.t[-1], 300)
        ax.plot(tt * 1e3, fit.curve(tt) * 1e3, "-", color="k", lw=1,
                label=f"{fit.name} fit (R² = {fit.r_squared:.5f})", zorder=3)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("x from inlet [mm]")
    _legend(ax, fontsize=8)


def plot_velocity(ax, rh: Rheology, label: str = "segments", color="C0", model: bool = True):
    seg = rh.segments
    if len(seg):
        ax.errorbar(seg["x_mid_mm"], seg["v_mm_s"], yerr=seg["v_err_mm_s"], fmt="o", color=color, label=label)
    fit = rh.model_fit
    if model and fit is not None and not fit.failed:  # the fitted front's own velocity (inertia included)
        tt = np.linspace(rh.trace.t.min(), rh.trace.t.max(), 400)
        xx = fit.curve(tt)
        ax.plot(xx * 1e3, np.gradient(xx, tt) * 1e3, "k-", lw=1, label="model")
    elif model and not len(seg):
        ax.text(0.5, 0.5, "nothing to show: no full segment and no fit", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("v [mm/s]")
    _legend(ax, fontsize=8)


def plot_flow_curve(ax, rh: Rheology, label: str = "γ̇_w (Rabinowitsch–Mooney)", color="C0", model: bool = True):
    seg = rh.segments
    if _no_stress(ax, seg, "τ_w"):
        return
    # error bars are magnitudes: a segment whose n′ makes γ̇_w negative has a negative product
    ax.errorbar(seg["gamma_w_1_s"], seg["tau_w_Pa"], xerr=np.abs(seg["gamma_w_err_1_s"]),
                yerr=np.abs(seg["tau_w_err_Pa"]), fmt="o", color=color, label=label)
    shown = "γ̇_a" in ax.get_legend_handles_labels()[1]  # one legend entry when curves are overlaid
    ax.plot(seg["gamma_a_1_s"], seg["tau_w_Pa"], "o", mfc="none", color=color, alpha=0.5,
            label=None if shown else "γ̇_a")
    fc = rh.fits.get("flow_curve")
    if model and fc is not None and not fc.failed:
        g = np.geomspace(seg["gamma_a_1_s"].min() * 0.9, seg["gamma_w_1_s"].max() * 1.1, 50)
        n, K = fc.params["n"], fc.params["K"]
        ax.plot(g, K * g**n, "k-", lw=1, label=f"τ = K γ̇ⁿ: K = {K:.3g} Pa·sⁿ, n = {n:.3f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(FormatStrFormatter("%g"))
    ax.set_xlabel("wall shear rate [1/s]")
    ax.set_ylabel("τ_w [Pa]")
    _legend(ax, fontsize=8)


def plot_viscosity(ax, rh: Rheology, label: str = "segments", color="C0", model: bool = True):
    seg = rh.segments
    if _no_stress(ax, seg, "η"):
        return
    if np.isfinite(seg["eta_mPa_s"]).any():
        ax.errorbar(seg["x_mid_mm"], seg["eta_mPa_s"], yerr=seg["eta_err_mPa_s"], fmt="o", color=color, label=label)
    elif model:
        ax.text(0.5, 0.9, "η per segment needs n′ from 3 segments or more", ha="center", va="center",
                transform=ax.transAxes, bbox={"fc": "white", "ec": "none", "alpha": 0.8})
    params = _model_params(rh)
    if model and params is not None:  # the wall viscosity along the fitted front
        K, n = params
        tt = np.linspace(rh.trace.t.min(), rh.trace.t.max(), 400)
        xx = rh.model_fit.curve(tt)
        gamma_w = rabinowitsch_mooney(apparent_shear_rate(np.gradient(xx, tt), rh.setup.height), n)
        ax.plot(xx * 1e3, K * gamma_w ** (n - 1) * 1e3, "k-", lw=1, label="model")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("η [mPa·s]")
    _legend(ax, fontsize=8)


def plot_overlay(ax, analysis: Analysis):
    ov = analysis.track.overlay
    if ov is None:
        ax.text(0.5, 0.5, "no refined frame to show", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    ax.imshow(ov.image, cmap="gray", vmin=0, vmax=255)
    band = analysis.track.band
    for r in (band.rows.start, band.rows.stop - 1):
        ax.axhline(r, color="y", lw=0.6, ls="--")
    ax.plot(ov.edges, ov.rows, "r.", ms=1)
    row_tip = ov.rows[np.argmax(ov.edges)] if analysis.track.direction == "left-to-right" else ov.rows[np.argmin(ov.edges)]
    ax.plot([ov.tip_u], [row_tip], "c+", ms=14, mew=2)
    view = analysis.survey.view if analysis.survey else None
    turned = view is not None and (view.axis == "vertical" or view.tilt_deg or view.roi or view.channel is not None)
    ax.set_title(f"frame {ov.frame}{' as tracked (turned: channel horizontal)' if turned else ''}: tracked edge "
                 "(red), leading edge (cyan), tracking band (yellow)", fontsize=9)
    ax.set_axis_off()


def plot_kymograph(ax, analysis: Analysis):
    """The band's mean grey level along the channel against frame, the tracked front on it:
    a front a person can check by eye, and one the tracker lost or left, at a glance."""
    track = analysis.track
    kymo = track.kymograph
    if kymo is None or not len(kymo):
        ax.text(0.5, 0.5, "no kymograph", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    w = track.width_px
    ax.imshow(kymo, cmap="gray", aspect="auto", interpolation="nearest", extent=(-0.5, w - 0.5, len(kymo) - 0.5, -0.5))
    u = track.x_px - 0.5 if track.direction == "left-to-right" else w - 0.5 - track.x_px
    ax.plot(u, track.frame, "r-", lw=0.8, label="tracked front")
    ax.set(xlabel="u along the channel [px]", ylabel="frame", title="kymograph: band mean grey level")
    _legend(ax, fontsize=7, loc="lower right")


def plot_budget(ax, analysis: Analysis):
    """The uncertainty budget as text (frontrheo.uncertainty): value ± statistical ±
    systematic, and the inputs largest contribution first with their sensitivities."""
    from .uncertainty import budget_of

    ax.set_axis_off()
    b = budget_of(analysis)
    text = "no uncertainty budget: no usable front fit" if b is None else "\n".join(b.lines(limit=8))
    _raster_text(ax, text, BUDGET_FONT_PT)
    ax.set_title("uncertainty budget (k = 1 tolerances; 95 % interval ± 2 u_c)", fontsize=9, loc="left")


#: the size of the budget's monospaced text [pt]
BUDGET_FONT_PT = 7.5
#: the report's resolution [dots per inch]
DPI = 90


def _raster_text(ax, text: str, size_pt: float) -> None:
    """Monospaced ``text`` (the same font and size) from the top left corner of ``ax``,
    rasterised by Pillow and placed pixel for pixel (the figure at :data:`DPI`): Matplotlib
    renders glyph by glyph, some 80 µs each, which for the budget's thousand glyphs took a
    fifth of the report's time. Pillow spaces the glyphs by their unhinted advance."""
    from matplotlib import font_manager
    from PIL import Image, ImageDraw, ImageFont

    fig = ax.figure
    px = size_pt * fig.dpi / 72.0
    font = ImageFont.truetype(font_manager.findfont(font_manager.FontProperties(family="monospace")), px)
    lines = text.split("\n")
    step = 1.2 * px  # Matplotlib's line spacing
    width = int(max(font.getlength(line) for line in lines)) + 2
    canvas = Image.new("L", (width, int(step * len(lines) + px)), 0)
    draw = ImageDraw.Draw(canvas)
    for i, line in enumerate(lines):
        draw.text((0, round(i * step)), line, font=font, fill=255)
    coverage = np.asarray(canvas)
    rgba = np.zeros(coverage.shape + (4,), np.uint8)
    rgba[..., 3] = coverage  # black text, its coverage as the opacity
    box = ax.get_position()
    x0, top = box.x0 * fig.bbox.width, box.y1 * fig.bbox.height
    fig.figimage(rgba, xo=int(round(x0)), yo=int(round(top)) - coverage.shape[0], origin="upper")


def report_figure(analysis: Analysis, path: str | Path) -> Path:
    """Write the analysis' report figure (PNG) to ``path``."""
    rh = analysis.rheology
    title = _title(analysis)
    fig = plt.figure(figsize=(12, 13.5), dpi=DPI)  # a fixed layout: constrained layout would lay the text out thrice
    top = 0.93 - 0.014 * max(title.count("\n") - 1, 0)  # room for each title line past two
    gs = fig.add_gridspec(4, 2, height_ratios=[0.9, 1, 1, 0.5], width_ratios=[1.6, 1], left=0.07, right=0.98,
                          bottom=0.03, top=top, hspace=0.32, wspace=0.2)
    plot_overlay(fig.add_subplot(gs[0, 0]), analysis)
    plot_kymograph(fig.add_subplot(gs[0, 1]), analysis)
    plot_front(fig.add_subplot(gs[1, 0]), rh)
    plot_velocity(fig.add_subplot(gs[1, 1]), rh)
    plot_flow_curve(fig.add_subplot(gs[2, 0]), rh)
    plot_viscosity(fig.add_subplot(gs[2, 1]), rh)
    plot_budget(fig.add_subplot(gs[3, :]), analysis)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})  # half the encoding time of level 6, +13 % bytes
    plt.close(fig)
    return Path(path)


#: characters per line of the report's title: a longer line runs off the figure's edges
TITLE_WIDTH = 110


def _title(analysis: Analysis) -> str:
    rh = analysis.rheology
    s = rh.setup
    head = f"{analysis.source.name}: b = {s.height * 1e6:.0f} µm, w = {s.width * 1e3:.2f} mm"
    if s.drive is not None:
        head += f", ΔP = {s.pressure or 0.0:.0f} Pa, p_c = {s.capillary_pressure:.0f} Pa"
    f = rh.model_fit
    if f is not None and f.failed:
        head += "\n" + "\n".join(textwrap.wrap(f"the {f.name} fit failed ({f.failed}): no value reported",
                                              TITLE_WIDTH))
    elif rh.fluid in ("newtonian", "power-law"):
        from .uncertainty import budget_of

        b = budget_of(analysis)
        u = {} if b is None else {k: e.combined for k, e in b.estimates.items()}
        if rh.fluid == "newtonian":
            head += (f"\nη = {fixed(f.params['eta'] * 1e3)} ± {u.get('eta', f.stderr['eta']) * 1e3:.2g} mPa·s "
                     f"(Newtonian; ± {'combined' if 'eta' in u else 'statistical'} standard uncertainty)")
        else:
            head += (f"\nK = {f.params['K']:.4g} ± {u.get('K', f.stderr['K']):.2g} Pa·sⁿ, n = {f.params['n']:.4f} ± "
                     f"{u.get('n', f.stderr['n']):.2g} (power law; ± {'combined' if 'K' in u else 'statistical'} "
                     "standard uncertainties)")
    return head
