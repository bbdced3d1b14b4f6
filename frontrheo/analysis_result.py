"""What an analysis yields: the :class:`Rheology` of a front trace
(:func:`frontrheo.analysis.analyze_trace`) and the :class:`Analysis` of a recording
(:func:`frontrheo.analysis.analyze_video`), which holds one.

They live apart from the pipeline so that what reads them (the uncertainty budget, the
summary, the report) does not depend on how they were made.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from .config import Setup
from .kinematics import FrontTrace
from .view import raw_direction
from .survey import Survey
from .track_result import TrackResult

if TYPE_CHECKING:
    from .fitting import FitResult


@dataclass
class Rheology:
    """Everything derived from a trace: segments table (unit-named columns), fits, the
    fluid model used and why, and notes for the user."""

    trace: FrontTrace
    setup: Setup
    segments: pd.DataFrame
    fits: dict[str, FitResult]
    fluid: str | None
    fluid_reason: str
    notes: list[str] = field(default_factory=list)
    checks: dict = field(default_factory=dict)  # inertia, entrance and capillary figures, summary keys
    budget: object | None = None  # the uncertainty budget, once computed (frontrheo.uncertainty)

    @property
    def model_fit(self) -> FitResult | None:
        """The front fit of the chosen fluid model (None without a pressure)."""
        key = {"newtonian": "newtonian", "power-law": "power_law"}.get(self.fluid or "")
        return self.fits.get(key)


@dataclass
class Analysis:
    """A recording's analysis: the tracking, the rheology, and how it was obtained."""

    source: Path
    rheology: Rheology
    track: TrackResult
    px_per_m: float
    scale_source: str
    fps: float
    fps_source: str
    frames_per_s: float
    truncated: bool
    survey: Survey | None = None

    @property
    def direction(self) -> str:
        """The way the liquid moves in the recording: left-to-right, right-to-left, up or down."""
        return self.track.direction if self.survey is None else raw_direction(self.survey.view.axis,
                                                                              self.track.direction)
