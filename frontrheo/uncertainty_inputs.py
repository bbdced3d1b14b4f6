"""What the uncertainty budget varies: the inputs of an analysis with their standard
uncertainties and sources.

The setup gives the geometry (b, w, each tube's L and r), the drive (ΔP, γ, θ), the density
and the entrance coefficients (:data:`frontrheo.inertia.ENTRANCE_RELATIVE_U`, a judgement)
when inertia is fitted, and the temperature. A recording adds its :class:`Video`: the frame
rate, the inlet offset (when x is measured from the frame's edge) and the scale, given or
read off the walls, where the channel's width in px carries the uncertainty
:func:`wall_width_uncertainty` measures.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .analysis_result import Analysis, Rheology
from .calibration import ChannelBand, find_channel, refine_wall
from .inertia import ENTRANCE_RELATIVE_U
from .inertia_check import density_of


@dataclass(frozen=True)
class Video:
    """What a recording adds to a trace's inputs: the scale [px/m] and where it came from
    (``given`` or ``channel walls``, with the walls' width in px and its uncertainty), the
    frame rate and the position [m] of the frame's inlet-side edge when x is measured from
    it (None: from an inlet found in the image)."""

    px_per_m: float
    scale_source: str
    fps: float
    fps_source: str
    edge: float | None
    wall_width_px: float | None = None
    wall_width_u: float | None = None
    wall_width_u_statistical: float | None = None  # its part from the scatter along the walls


def video_of(analysis: Analysis) -> Video:
    """The recording's inputs (:class:`Video`) of an analysis; the walls' width uncertainty
    measured on the survey's background (:func:`wall_width_uncertainty`)."""
    edge = analysis.rheology.setup.edge_offset if analysis.track.inlet_px is None else None
    width_px = width_u = stat = None
    if analysis.scale_source == "channel walls" and analysis.survey is not None:
        width_px = analysis.survey.band.width_px
        stat, edge_u = wall_width_uncertainty(analysis.survey.background, analysis.survey.band)
        width_u = float(np.hypot(stat, edge_u))
    return Video(analysis.px_per_m, analysis.scale_source, analysis.fps, analysis.fps_source, edge, width_px, width_u,
                 stat)


def wall_width_uncertainty(background: np.ndarray, band: ChannelBand, block: int = 40) -> tuple[float, float]:
    """Standard uncertainties [px] of the channel's width read off its walls: (statistical,
    edge definition), to be added in quadrature.

    The first is the scatter of the width measured in blocks of ``block`` columns along the
    walls (its standard error): a recording's own. The second, the same for every recording
    through the same optics, is where the channel's edge lies within each wall's image (type B
    judgements), two parts in quadrature:

    * the wall fit's position (a line sharing its centre with a step,
      :func:`frontrheo.calibration.refine_wall`) against the centroid of the wall's edge signal
      (the row profile's gradient within 10 px), their difference taken as one standard
      uncertainty per wall (two fair definitions of the edge), the walls independent;
    * where a wall shows as a line, the channel's edge may lie anywhere across it (at its
      centre, where the width is read, or at its inner flank, as for a wall drawn in the wall's
      material): a rectangular distribution over the line's image, whose standard deviation is
      the fitted line's width s₂ (a box of width W gives W/√12), the same on both walls (one
      optics, one convention), so the two add.
    """
    lo, hi = int(max(band.start, 0)), int(min(band.stop, background.shape[1] - 1)) + 1
    widths = []
    for c in range(lo, max(hi - block + 1, lo + 1), block):
        b = find_channel(background[:, c:c + block])
        if b.found:
            widths.append(b.width_px)
    stat = float(np.std(widths, ddof=1) / np.sqrt(len(widths))) if len(widths) > 1 else 0.0
    profile = background[:, lo:hi].astype(np.float64).mean(axis=1)
    grad = np.abs(np.gradient(gaussian_filter1d(profile, 0.5)))
    edge2 = lines = 0.0
    for wall in (band.top, band.bottom):
        rows = np.arange(max(int(round(wall)) - 10, 0), min(int(round(wall)) + 11, len(grad)))
        signal = np.clip(grad[rows] - np.median(grad), 0.0, None)
        centroid = float(np.sum(signal * rows) / np.sum(signal)) if signal.sum() > 0 else wall
        edge2 += (centroid - wall) ** 2
        lines += refine_wall(profile, int(round(wall)))[2]
    cos = float(np.cos(np.radians(band.tilt_deg)))
    return stat * cos, float(np.hypot(np.sqrt(edge2), lines)) * cos


def inputs_of(rh: Rheology, video: Video | None) -> dict[str, tuple[float, float | None, str]]:
    """The inputs of ``rh`` (and of its recording, ``video``): input key -> (value [SI],
    standard uncertainty or None where no tolerance is given, source)."""
    s, tol = rh.setup, rh.setup.tolerances

    def given(key, value):
        return value, tol.get(key), "given"

    out = {"height": given("height", s.height), "width": given("width", s.width)}
    if s.pressure is not None:
        out["pressure"] = given("pressure", s.pressure)
    for i, t in enumerate(s.tubes):
        out[f"tube{i}_length"] = given(f"tube{i}_length", t.length)
        out[f"tube{i}_radius"] = given(f"tube{i}_radius", t.radius)
    if s.surface_tension is not None:
        out["surface_tension"] = given("surface_tension", s.surface_tension)
        out["contact_angle"] = given("contact_angle", s.contact_angle)
    if rh.checks.get("inertia_modelled"):
        rho, source = density_of(s)
        out["density"] = (rho, tol.get("density"), source)
        out["entrance"] = (1.0, ENTRANCE_RELATIVE_U, "model (a judgement: the port and tube ends are not seen)")
    elif s.density is not None:
        out["density"] = given("density", s.density)
    if video is not None:
        out["fps"] = (video.fps, tol.get("fps") if video.fps_source == "given" else None, video.fps_source)
        if video.scale_source == "given":
            out["scale"] = given("scale", video.px_per_m)
        elif video.wall_width_px is not None:
            out["wall_width_px"] = (video.wall_width_px, video.wall_width_u, "measured (channel walls)")
        if video.edge is not None:
            out["inlet_offset"] = given("inlet_offset", s.edge_offset)
    if s.temperature is not None:
        out["temperature"] = given("temperature", s.temperature)
    return out
