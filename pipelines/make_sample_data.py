"""Regenerate the bundled sample recordings in sample_data/ with their ground truth.

Each sample is a synthetic MJPG video (frontrheo.synthetic) of a front following the
lumped theory, a sidecar TOML with its setup (what `frontrheo analyze` reads), and
`<name>.truth.csv` with the true leading-edge position per frame.

    python pipelines/make_sample_data.py [--out sample_data]
"""
from __future__ import annotations

import argparse
from pathlib import Path

from frontrheo.config import build_setup
from frontrheo.synthetic import Look, filling_trace, synthesize

LOOK = Look(width_px=800, height_px=300, px_per_m=120e3)

#: name -> (sidecar keys, fluid (K [Pa·sⁿ], n), fps, frames, entry time [s], look changes)
SAMPLES = {
    "water_150um": ({"height": "150um", "width": "1mm", "pressure": "500Pa", "tube": ["1cm:125um"],
                     "surface_tension": "72.8mN/m", "contact_angle": "75deg", "inlet_offset": "0.5mm"},
                    (1.0e-3, 1.0), 500.0, 150, 0.030, {}),
    "water_300um": ({"height": "300um", "width": "1mm", "pressure": "300Pa", "tube": ["2cm:250um"],
                     "inlet_offset": "0.5mm"},
                    (1.0e-3, 1.0), 1000.0, 130, 0.010, {"seed": 1}),
    "xanthan_300um": ({"height": "300um", "width": "1mm", "pressure": "500Pa", "tube": ["1cm:250um"],
                       "inlet_offset": "0.5mm"},
                      (0.1, 0.6), 500.0, 180, 0.025, {"seed": 2, "liquid": 110.0}),
}


def make(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, (keys, (K, n), fps, frames, t_enter, changes) in SAMPLES.items():
        setup = build_setup(keys)
        t, x = filling_trace(setup, K, n, fps, frames, t_enter)
        look = LOOK.with_(inlet_offset=setup.edge_offset, **changes)
        truth = synthesize(out / f"{name}.avi", t, x, look, fps)
        truth.to_csv(out / f"{name}.truth.csv", index=False, float_format="%.6f")
        sidecar = dict(keys, fps=fps)
        fluid = f"# truth: K = {K} Pa·s^n, n = {n}" + (f" (η = {K * 1e3:g} mPa·s)" if n == 1 else "")
        (out / f"{name}.toml").write_text(
            f"# setup of {name}.avi (synthetic, pipelines/make_sample_data.py)\n{fluid}\n"
            + "".join(f"{k} = {_toml(v)}\n" for k, v in sidecar.items()))
        size = (out / f"{name}.avi").stat().st_size / 1e6
        print(f"{name}: {frames} frames at {fps:g} fps, {size:.1f} MB")


def _toml(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_toml(i) for i in v) + "]"
    return f'"{v}"' if isinstance(v, str) else repr(v)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "sample_data")
    make(ap.parse_args().out)
