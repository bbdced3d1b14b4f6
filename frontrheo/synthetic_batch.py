"""Synthetic replicate sets for ``frontrheo batch``: several recordings per condition, each
a :func:`frontrheo.synthetic.synthesize` video of the lumped-theory front with its own
sidecar TOML, differing in entry time (after the tracker's warm-up frames) and noise seed (used by the batch tests and
``pipelines/batch_timing.py``)."""
from __future__ import annotations

from pathlib import Path

from .config import build_setup
from .synthetic import Look, filling_trace, synthesize

#: condition -> sidecar keys; the truth is water, η = 1 mPa·s
CONDITIONS = {
    "p300": {"height": "150um", "width": "1mm", "pressure": "300Pa", "tube": ["1cm:125um"],
             "inlet_offset": "0.3mm", "segment": "0.5mm", "fps": 250},
    "p500": {"height": "150um", "width": "1mm", "pressure": "500Pa", "tube": ["1cm:125um"],
             "inlet_offset": "0.3mm", "segment": "0.5mm", "fps": 400},
}
ETA_TRUE = 1.0e-3  # Pa·s


def write_replicates(folder: str | Path, replicates: int = 3, look: Look = Look(width_px=400, height_px=160,
                     px_per_m=100e3), frames: int = 80, conditions: dict = CONDITIONS) -> list[Path]:
    """Write ``replicates`` recordings of every condition into ``folder`` as
    ``<condition>_<k>.avi`` with sidecars; returns the video paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for c, (name, keys) in enumerate(conditions.items()):
        setup = build_setup(keys)
        for k in range(replicates):
            t, x = filling_trace(setup, ETA_TRUE, 1.0, keys["fps"], frames, t_enter=(12 + 3 * k) / keys["fps"])
            video = folder / f"{name}_{k + 1}.avi"
            synthesize(video, t, x, look.with_(inlet_offset=setup.edge_offset, seed=10 * c + k), keys["fps"])
            video.with_suffix(".toml").write_text("".join(f"{key} = {_toml(v)}\n" for key, v in keys.items()))
            paths.append(video)
    return paths


def _toml(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_toml(i) for i in v) + "]"
    return f'"{v}"' if isinstance(v, str) else repr(v)
