"""From a surveyed recording's frames and pixels to time and position.

:func:`frontrheo.analysis.analyze_video` takes from here the frame rate (given or the
container's), the image scale (given or read off the channel walls), where the user says
the channel begins in the tracker's image, and the notes that tell the user how the
recording was read (direction, region, colour channel, tilt, walls, inlet).
"""
from __future__ import annotations

from .calibration import ChannelBand
from .config import Setup
from .errors import SetupError, TrackingError
from .inlet_position import WET_EDGE
from .survey import Survey
from .track_result import TrackResult
from .view import raw_direction


def frame_rate(container: float | None, given: float | None) -> tuple[float, str]:
    """The frame rate [1/s] and its source: the setup's where given, else the container's."""
    if given is not None:
        return given, "given"
    if container is None:
        raise SetupError("the recording carries no frame rate: pass --fps")
    return container, "container"


def image_scale(band: ChannelBand, setup: Setup) -> tuple[float, str]:
    """The image scale [px/m] and its source: the setup's where given, else the distance
    between the walls in px over theirs (:attr:`Setup.wall_distance`: w, or a slice's b)."""
    if setup.scale is not None:
        return setup.scale, "given"
    if not band.found:
        raise TrackingError("no channel walls found in the recording, so the scale cannot be calibrated: "
                            "pass --scale (e.g. 20px/mm); frontrheo inspect shows what was found")
    return band.width_px / setup.wall_distance, "channel walls"


def inlet_px(look: Survey, setup: Setup, px_per_m: float) -> float | None:
    """Where the user says the channel begins, px from the tracker image's inlet-side edge."""
    if setup.inlet_at is None and setup.edge_offset >= 0:
        return None
    if look.direction is None:
        raise SetupError("the flow direction was not seen in the survey: pass --direction with the inlet's position")
    w = look.view.shape[1]
    if setup.inlet_at is not None:
        u = look.view.along(setup.inlet_at)
        if not -0.5 <= u <= w - 0.5:
            raise SetupError(f"--inlet-at {setup.inlet_at:g} px lies outside the analysed image")
    else:
        u = -setup.edge_offset * px_per_m - 0.5
        if u > w - 0.5:
            raise SetupError(f"inlet offset {setup.edge_offset * 1e3:g} mm puts the inlet beyond the image")
        return u + 0.5
    return u + 0.5 if look.direction == "left-to-right" else w - 0.5 - u


def view_notes(look: Survey, track: TrackResult, setup: Setup) -> list[str]:
    """How the recording was read, for the user."""
    v, b = look.view, look.band
    notes = [f"flow {raw_direction(v.axis, track.direction)} (axis from the {look.axis_source})"]
    if v.roi is not None:
        notes.append(f"analysed the region x, y, w, h = {', '.join(map(str, v.roi))} px")
    if v.channel is not None:
        notes.append(f"colour recording: read in its {'BGR'[v.channel]} channel (most contrast)"
                     + (", inverted" if v.invert else ""))
    if v.tilt_deg:
        notes.append(f"the channel is tilted by {v.tilt_deg:.2f}° in the image: positions are measured along it")
    if look.several_channels():
        notes.append(f"warning: {look.several_channels()}")
    if look.lines_not_walls():
        notes.append(look.lines_not_walls())
    if not b.found:
        notes.append("no channel walls found: tracked over the whole width of the image"
                     + (" (region of interest)" if v.roi else ""))
    if track.inlet_px is not None:
        source = {"given": "as given" if setup.inlet_at is not None else "from the negative inlet offset",
                  "walls begin": "where the walls begin"}.get(track.inlet_source, f"at the {track.inlet_source}")
        notes.append(f"x is measured from the inlet {track.inlet_px:.1f} px into the image ({source})")
        if track.inlet_source == WET_EDGE:
            notes.append("warning: without walls, x = 0 is taken where the region wet in the first frame ends; "
                         "if the liquid had entered the view before the recording began, η is off: give the inlet "
                         "(--inlet-offset 0mm puts it at the frame's edge, --inlet-at PX anywhere)")
    return notes
