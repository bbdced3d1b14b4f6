"""The replicate statistics of a batch: per group of successful recordings, the estimates'
statistics, the mean front and the per-segment statistics (:mod:`frontrheo.groups`); per
group made at two or more pressures, the pressure-series fit
(:func:`frontrheo.group_fit.fit_pressure_series`); and the files they are written to
(batch.csv, groups.csv/.json, group_fronts.csv, group_segments.csv, batch_report.png,
group_fits.json), each replaced atomically.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .batch import Job, read_summary
from .errors import FrontrheoError
from .groups import estimate_stats, mean_front, segment_stats
from .jsonable import records
from .results_folder import atomic_file


def group_statistics(table: pd.DataFrame, out: str | Path) -> dict[str, dict]:
    """Per group of successful recordings: estimate statistics, the mean front and the
    per-segment statistics, from the per-recording results under ``out``."""
    out = Path(out)
    groups: dict[str, dict] = {}
    good = table[table["status"].isin(["ok", "current"])]
    for group, part in good.groupby("group", sort=True):
        folders = [out / r for r in part["result"]]
        summaries = [read_summary(f) for f in folders]
        fronts = [pd.read_csv(f / "front.csv") for f in folders]
        front, x_ref = mean_front(fronts)
        inputs = summaries[0]["inputs"]
        stats = {"group": group, "height_um": inputs["height_um"], "pressure_Pa": inputs["pressure_Pa"],
                 **estimate_stats(summaries), "n_failed": int((table["group"] == group).sum() - len(part)),
                 "x_ref_mm": x_ref, "recordings": list(part["recording"])}
        groups[group] = {"stats": stats, "front": front,
                         "segments": segment_stats([pd.read_csv(f / "segments.csv") for f in folders])}
    return groups


def write_batch_outputs(table: pd.DataFrame, groups: dict[str, dict], out: str | Path) -> None:
    """batch.csv, groups.csv/.json, group_fronts.csv, group_segments.csv, batch_report.png,
    each replaced atomically."""
    from .batch_report import batch_figure
    from .output import write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_file(out / "batch.csv", lambda p: table.to_csv(p, index=False, float_format="%.6g"))
    stats = [g["stats"] for g in groups.values()]
    columns = [k for k in (stats[0] if stats else {}) if k != "recordings"]
    atomic_file(out / "groups.csv", lambda p: pd.DataFrame(stats, columns=columns).to_csv(p, index=False, float_format="%.6g"))
    atomic_file(out / "group_fronts.csv", lambda p: _stacked(groups, "front").to_csv(p, index=False, float_format="%.6g"))
    atomic_file(out / "group_segments.csv",
            lambda p: _stacked(groups, "segments").to_csv(p, index=False, float_format="%.6g"))
    doc = {"software": "frontrheo", "version": __version__,
           "groups": [{**g["stats"], "segments": records(g["segments"])} for g in groups.values()]}
    atomic_file(out / "groups.json", lambda p: write_json(p, doc))
    atomic_file(out / "batch_report.png", lambda p: batch_figure(groups, p))


def _stacked(groups: dict[str, dict], key: str) -> pd.DataFrame:
    parts = [g[key].assign(group=name) for name, g in groups.items()]
    if not parts:
        return pd.DataFrame(columns=["group"])
    data = pd.concat(parts, ignore_index=True)
    return data[["group", *[c for c in data if c != "group"]]]


def pressure_series(table: pd.DataFrame, jobs: list[Job], out: str | Path) -> dict[str, dict]:
    """The pressure-series fit of each group of successful recordings made at two or more
    pressures: group -> {"recordings": names, "fit": GroupFit summary} (or "error": why not),
    Newtonian when every recording was found so, a power law otherwise; p_c fitted."""
    from .group_fit import fit_pressure_series
    from .kinematics import FrontTrace

    out = Path(out)
    setups = {j.name: j.setup for j in jobs}
    good = table[table["status"].isin(["ok", "current"])]
    series: dict[str, dict] = {}
    for group, part in good.groupby("group", sort=True):
        names = list(part["recording"])
        if len({setups[r].pressure for r in names}) < 2:
            continue
        recordings, scales = [], []
        for name, folder in zip(names, part["result"]):
            f = pd.read_csv(out / folder / "front.csv")
            recordings.append((FrontTrace(f["frame"].to_numpy(), f["t_s"].to_numpy(float), f["x_mm"].to_numpy(float) * 1e-3,
                                          f["x_err_mm"].to_numpy(float) * 1e-3), setups[name]))
            scales.append(_scale_uncertainty(read_summary(out / folder)))
        fluid = "newtonian" if (part["fluid"] == "newtonian").all() else "power-law"
        try:
            fit = fit_pressure_series(recordings, fluid, scale_u=max(c for c, _, _, _ in scales),
                                      scale_u_each=[e for _, e, _, _ in scales], origins=[o for _, _, o, _ in scales],
                                      wall_scaled=[w for _, _, _, w in scales])
            series[group] = {"recordings": names, "fit": fit.summary()}
        except FrontrheoError as exc:
            series[group] = {"recordings": names, "error": str(exc)}
        except Exception as exc:  # a crash in one group must not stop the others
            series[group] = {"recordings": names, "error": f"unexpected {type(exc).__name__}: {exc}"}
    return series


def _scale_uncertainty(summ: dict) -> tuple[float, float, float, bool]:
    """(common, own) relative standard uncertainty of a recording's image scale, the
    position [m] its x is scaled about and whether the scale was read off the walls, from its
    summary.json: a given scale's tolerance is common to a series; one read off the walls has
    a part of its own, their scatter."""
    budget = summ.get("uncertainty_budget") or {}
    terms = {t["input"]: t for t in budget.get("terms", [])}
    common = own = 0.0
    if "scale" in terms and terms["scale"]["u_SI"]:
        common = terms["scale"]["u_SI"] / terms["scale"]["value_SI"]
    elif "wall_width_px" in terms and terms["wall_width_px"]["u_SI"]:
        t = terms["wall_width_px"]
        own = (budget.get("wall_width_u_statistical_px") or 0.0) / t["value_SI"]
        common = float(np.sqrt(max((t["u_SI"] / t["value_SI"]) ** 2 - own**2, 0.0)))
    origin = summ["inputs"]["inlet_offset_mm"] * 1e-3 if summ.get("inlet", {}).get("px_from_edge") is None else 0.0
    return common, own, origin, "wall_width_px" in terms


def write_pressure_series(series: dict[str, dict], out: str | Path) -> None:
    """group_fits.json (atomically): the pressure-series fits of :func:`pressure_series`."""
    from .output import write_json

    doc = {"software": "frontrheo", "version": __version__, "pressure_series": series}
    atomic_file(Path(out) / "group_fits.json", lambda p: write_json(p, doc))
