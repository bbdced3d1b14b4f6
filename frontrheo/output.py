"""Writing an analysis: CSV tables, summary.json and the report figure, atomically.

All files are first written into a hidden sibling folder, which then replaces the
output folder in one rename: a failure leaves no half-written results behind.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from .analysis import Analysis, summary


@contextmanager
def atomic_folder(out: str | Path):
    """Yield a temporary folder that becomes ``out`` when the block succeeds."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}")
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def front_table(analysis: Analysis) -> pd.DataFrame:
    """front.csv: frame, time, position from the inlet with its error, and the model."""
    rh = analysis.rheology
    tr = rh.trace
    table = pd.DataFrame({"frame": tr.frame, "t_s": tr.t, "x_mm": tr.x * 1e3, "x_err_mm": tr.x_err * 1e3,
                          "x_px": analysis.track.x_px, "x_err_px": analysis.track.x_err_px})
    fit = rh.model_fit or rh.fits["exponent"]
    table["x_model_mm"] = fit.curve(tr.t) * 1e3
    return table


def write_results(analysis: Analysis, out: str | Path) -> Path:
    """Write front.csv, segments.csv, summary.json and report.png into ``out``."""
    from .report import report_figure

    out = Path(out)
    with atomic_folder(out) as tmp:
        front_table(analysis).to_csv(tmp / "front.csv", index=False, float_format="%.6g")
        analysis.rheology.segments.to_csv(tmp / "segments.csv", index=False, float_format="%.6g")
        write_json(tmp / "summary.json", summary(analysis))
        report_figure(analysis, tmp / "report.png")
    return out


def write_json(path: Path, data: dict) -> None:
    with open(path, "w") as fh:
        json.dump(data, fh, indent=2, default=_json_default)
        fh.write("\n")


def _json_default(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, Path):
        return str(v)
    raise TypeError(f"cannot write {type(v).__name__} to JSON")
