"""Replicate statistics: mean ± standard deviation over the recordings of one condition.

Thesis §5.2.1 and §6.3–6.4 average at least three replicate recordings per condition.
Three kinds of statistics, all with the sample standard deviation (ddof = 1) and the
number of replicates (NaN / None for a single replicate):

* :func:`mean_front` — x(t) on a common time grid. Replicates start at different moments,
  so each is shifted in time to pass a common reference position ``x_ref`` (the furthest
  of the replicates' first tracked positions, which all of them cover) at ``t_ref``.
* :func:`segment_stats` — segmented v, τ_w, γ̇_a, γ̇_w, η per segment (same x_mid).
* :func:`estimate_stats` — the global estimates of each recording's summary.json.

Inputs are the tables :mod:`frontrheo.output` writes (front.csv, segments.csv, summary.json).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import pandas as pd

#: segments.csv column -> name of its standard-deviation column
SEGMENT_COLUMNS = {"v_mm_s": "v_std_mm_s", "tau_w_Pa": "tau_w_std_Pa", "gamma_a_1_s": "gamma_a_std_1_s",
                   "gamma_w_1_s": "gamma_w_std_1_s", "eta_mPa_s": "eta_std_mPa_s"}

#: group statistic -> (summary.json key, factor to the statistic's unit, std name)
ESTIMATES = {"eta_mPa_s": ("eta_Pa_s", 1e3, "eta_std_mPa_s"), "K_Pa_sn": ("K_Pa_sn", 1.0, "K_std_Pa_sn"),
             "n": ("n", 1.0, "n_std"),
             "eta_segments_mPa_s": ("eta_segments_mean_Pa_s", 1e3, "eta_segments_std_mPa_s"),
             "r_squared": ("r_squared", 1.0, "r_squared_std")}


def reference_position(fronts: Sequence[pd.DataFrame]) -> float:
    """x_ref [mm]: the furthest first tracked position, which every replicate passes."""
    return float(max(f["x_mm"].iloc[0] for f in fronts))


def passing_time(front: pd.DataFrame, x_mm: float) -> float:
    """Time [s] at which the front first reaches ``x_mm``, linear between samples."""
    t, x = front["t_s"].to_numpy(float), front["x_mm"].to_numpy(float)
    k = int(np.argmax(x >= x_mm))
    if x[k] < x_mm:
        raise ValueError(f"the front never reaches {x_mm} mm")
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (x_mm - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1]))


def aligned_fronts(fronts: Sequence[pd.DataFrame],
                   t_ref: Callable[[float], float] = lambda _x: 0.0) -> tuple[list[pd.DataFrame], float]:
    """The fronts shifted in time to pass x_ref at ``t_ref(x_ref)`` [s]; returns them and x_ref [mm]."""
    x_ref = reference_position(fronts)
    shifted = []
    for f in fronts:
        g = f[["t_s", "x_mm"]].copy()
        g["t_s"] += t_ref(x_ref * 1e-3) - passing_time(f, x_ref)
        shifted.append(g)
    return shifted, x_ref


def mean_front(fronts: Sequence[pd.DataFrame], t_ref: Callable[[float], float] = lambda _x: 0.0) -> tuple[pd.DataFrame, float]:
    """Mean ± std of x(t) over aligned replicates on a common grid [t_s, x_mm, x_std_mm, n].

    The grid spans the times all replicates cover, at the finest median frame interval;
    it is empty when some replicate never reaches x_ref. Returns the table and x_ref [mm]
    (see the module docstring).
    """
    columns = ["t_s", "x_mm", "x_std_mm", "n_replicates"]
    if any(f["x_mm"].max() < reference_position(fronts) for f in fronts):
        return pd.DataFrame(columns=columns), reference_position(fronts)
    shifted, x_ref = aligned_fronts(fronts, t_ref)
    t_lo = max(f["t_s"].iloc[0] for f in shifted)
    t_hi = min(f["t_s"].iloc[-1] for f in shifted)
    step = min(float(np.median(np.diff(f["t_s"]))) for f in shifted)
    grid = np.arange(t_lo, t_hi + 0.5 * step, step) if t_hi > t_lo else np.array([t_lo])
    grid = grid[grid <= t_hi]
    xs = np.array([np.interp(grid, f["t_s"], f["x_mm"]) for f in shifted])
    return pd.DataFrame({"t_s": grid, "x_mm": xs.mean(axis=0), "x_std_mm": _std(xs),
                         "n_replicates": len(shifted)}, columns=columns), x_ref


def segment_stats(tables: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """Mean, std and replicate count per segment midpoint of the segments.csv tables."""
    cols = [c for c in SEGMENT_COLUMNS if all(c in t for t in tables)]
    frames = [t[["x_mid_mm", *cols]] for t in tables if len(t)]
    if not frames:
        return pd.DataFrame(columns=["x_mid_mm", "n_replicates"])
    data = pd.concat(frames, ignore_index=True)
    data["x_mid_mm"] = data["x_mid_mm"].round(6)
    rows = []
    for x_mid, part in data.groupby("x_mid_mm", sort=True):
        row = {"x_mid_mm": x_mid, "n_replicates": len(part)}
        for c in cols:
            values = part[c].to_numpy(float)
            row[c], row[SEGMENT_COLUMNS[c]] = float(np.mean(values)), _std(values[:, None])[0]
        rows.append(row)
    return pd.DataFrame(rows)


def estimate_stats(summaries: Sequence[dict]) -> dict:
    """Mean, std and count of each global estimate over the recordings' summaries."""
    out: dict = {"n_replicates": len(summaries),
                 "fluid": "/".join(sorted({str(s.get("fluid")) for s in summaries}))}
    for name, (key, factor, std_name) in ESTIMATES.items():
        values = np.array([s[key] * factor for s in summaries if s.get(key) is not None], float)
        out[name] = float(values.mean()) if len(values) else None
        out[std_name] = float(_std(values[:, None])[0]) if len(values) > 1 else None
    return out


def _std(values: np.ndarray):
    """Sample std along axis 0 (NaN where there are fewer than two values)."""
    if values.shape[0] < 2:
        return np.full(values.shape[1:], np.nan)
    return values.std(axis=0, ddof=1)
