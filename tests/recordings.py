"""Small synthetic recordings of known front position, for the frontrheo tests."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from frontrheo.config import Setup
from frontrheo.inertia import Inertia, integrate
from frontrheo.inertia_check import density_of
from frontrheo.synthetic import Look, filling_trace, synthesize
from frontrheo.theory import Tube

#: small, fast frames: 480 x 160 px at 100 px/mm, channel band 100 px
SMALL = Look(width_px=480, height_px=160, px_per_m=100e3, inlet_offset=0.5e-3, dust=10)
WATER_150 = Setup(height=150e-6, width=1e-3, pressure=500.0, tubes=(Tube(0.01, 125e-6),), inlet_offset=0.5e-3)


@dataclass
class Recording:
    path: Path
    truth: pd.DataFrame
    setup: Setup
    look: Look
    fps: float


def make_recording(path: Path, setup: Setup = WATER_150, K: float = 1e-3, n: float = 1.0, fps: float = 500.0,
                   frames: int = 110, t_enter: float = 0.03, look: Look = SMALL, x=None) -> Recording:
    """Render a recording of the lumped-theory front (or of the given positions ``x``)."""
    t, x_th = filling_trace(setup, K, n, fps, frames, t_enter)
    x = x_th if x is None else x
    truth = synthesize(path, t, x, look.with_(inlet_offset=setup.edge_offset), fps)
    return Recording(path, truth, setup, look, fps)


def moving_front(t, setup: Setup, K: float = 1e-3, n: float = 1.0, x0: float = 0.5e-3,
                 drive: float | None = None) -> np.ndarray:
    """Positions [m] at the times ``t`` of a front passing ``x0`` at t = 0 on its way: the
    lumped balance with the liquid's inertia and the entrance losses, at the setup's density
    (water's without one), driven by the setup's drive (or ``drive`` [Pa])."""
    drive = setup.drive if drive is None else drive
    return integrate(t, drive, K, n, setup.channel, setup.tubes, Inertia(density_of(setup)[0]), 0.0, x0)[0]


def tracking_error(truth: pd.DataFrame, frame, x_px, skip: int = 3):
    """RMS and mean error [px] of tracked positions against the truth (first ``skip``
    tracked frames, coarse-only while the front enters, left out)."""
    g = truth.set_index("frame").loc[np.asarray(frame), "x_px"].to_numpy()
    err = (np.asarray(x_px) - g)[skip:]
    return float(np.sqrt(np.nanmean(err**2))), float(np.nanmean(err))
