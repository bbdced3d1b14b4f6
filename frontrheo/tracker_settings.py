"""The front tracker's settings (:func:`frontrheo.tracking.track_front`): which way the
liquid flows, how it looks against the dry channel, and the tuning of the search."""
from __future__ import annotations

from dataclasses import dataclass

DIRECTIONS = ("auto", "left-to-right", "right-to-left")
LIQUIDS = ("darker", "brighter")
AXES = ("horizontal", "vertical")


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of :func:`~frontrheo.tracking.track_front`; the defaults suit 8-bit
    recordings of 100–300 px across the channel. ``inlet_px`` fixes where the channel
    begins (px from the image's inlet-side edge; None: that edge, the walls' beginning or
    the edge of ``wet_until``, the image u where a region wet from the start ends);
    ``inlet_beyond_edge``, that it begins at the frame's edge or beyond (an inlet offset ≥ 0 given)."""

    warmup: int = 10  # frames of dry channel that train the background model
    history: int = 200  # MOG2 history during warm-up
    var_threshold: float = 25.0  # MOG2 squared Mahalanobis threshold
    downscale: int = 2  # binning of the band for the coarse search
    refine: bool = True  # sub-pixel refinement of the leading edge
    min_area: float = 0.004  # smallest front blob, as a fraction of the band's area
    direction: str = "auto"
    liquid: str = "darker"  # how the liquid looks against the dry channel
    lost_frames: int = 10  # frames without a front after which the trace ends
    edge_reach_px: int = 6  # half-width of each row's sub-pixel window
    meniscus_px: int = 48  # how far a row's edge may trail the tip (at least half the band)
    min_travel: float = 0.02  # the least distance a front must cover, as a fraction of the view (≥ 10 px)
    inlet_px: float | None = None
    wet_until: float | None = None
    inlet_beyond_edge: bool = False
    axis: str = "horizontal"  # the recording's channel axis (the view turns a vertical one): what a refusal names

    def __post_init__(self):
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {DIRECTIONS}, got {self.direction!r}")
        if self.liquid not in LIQUIDS:
            raise ValueError(f"liquid must be one of {LIQUIDS}, got {self.liquid!r}")
        if self.axis not in AXES:
            raise ValueError(f"axis must be one of {AXES}, got {self.axis!r}")
        if self.warmup < 1 or self.downscale < 1:
            raise ValueError("warmup and downscale must be at least 1")

    @property
    def sign(self) -> float:
        """The sign of the liquid's change against the dry channel: −1 darker, +1 brighter."""
        return -1.0 if self.liquid == "darker" else 1.0
