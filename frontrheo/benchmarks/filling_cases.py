"""The synthetic filling recordings of known truth that the tracking benchmarks render: water in
150 and 300 µm channels at 300–500 Pa and a shear-thinning fluid (n = 0.6) at 300–700 Pa,
seen by the thesis camera (``pipelines/analyze_benchmark.py``, ``pipelines/tracking_speed_accuracy.py``)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from frontrheo.config import build_setup
from frontrheo.synthetic import Look, filling_trace, synthesize
from frontrheo.theory import front_velocity

LOOK = Look(width_px=800, height_px=600, px_per_m=200e3, noise=4.0)
WATER = (1e-3, 1.0)
XANTHAN = (0.1, 0.6)


def cases(quick: bool):
    """(name, setup keys, (K, n)) of every recording; ``quick``: one water and one n = 0.6."""
    water = [("150um", "2cm:125um", p) for p in (300, 400, 500)] + [("300um", "2cm:250um", p) for p in (300, 400, 500)]
    thinning = [("300um", "1cm:250um", p) for p in (300, 500, 700)]
    if quick:
        water, thinning = water[2:3], thinning[1:2]
    for fluid, group in ((WATER, water), (XANTHAN, thinning)):
        for height, tube, p in group:
            yield f"{'water' if fluid is WATER else 'n0.6'}_{height}_{p}Pa", {
                "height": height, "pressure": f"{p}Pa", "tube": [tube], "inlet_offset": "0.5mm"}, fluid


def render_case(path: Path, keys: dict, fluid, look: Look, px_per_frame: float = 5.0):
    """Render a case at a frame rate giving ~``px_per_frame`` at the entry, until the front leaves."""
    setup = build_setup(keys)
    K, n = fluid
    v0 = float(front_velocity(setup.edge_offset, setup.drive, K, n, setup.channel, setup.tubes))
    fps = float(np.clip(round(v0 * look.px_per_m / px_per_frame), 20, 1000))
    t_enter = 15 / fps
    x_end = setup.edge_offset + look.width_px / look.px_per_m
    t, x = filling_trace(setup, K, n, fps, 2000, t_enter)
    frames = min(int(np.argmax(x > x_end)) + 10 if np.any(x > x_end) else 2000, 2000)
    t, x = t[:frames], x[:frames]
    truth = synthesize(path, t, x, look.with_(inlet_offset=setup.edge_offset), fps)
    return replace(setup, fps=fps), truth
