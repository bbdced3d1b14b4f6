"""Failure map of the channel scene (sph2d): inlet pressure × spacing × time-step factor.

The water case of ``sph/cases/channel/water_300um.toml`` (300 µm × 1 mm channel, 2 cm ×
250 µm tube, θ = 70°), cut to a short fill (:data:`FILL`), is run at every inlet pressure of
:data:`PRESSURES` for each (spacing, acoustic Courant number ``cfl``, sound-speed rule) row
of :data:`ROWS`: the scene's own c0 (it grows with ΔP), or c0 held at the value the scene picks
at the default 300 Pa while ΔP rises (the thesis' fixed-c0 setting, pressures
:data:`FIXED_C0_PRESSURES`); one ``nice``-d ``sph`` process per point
(:func:`sph.validation.channel_points.run_point`). A row is
scanned from benign to harsh pressure and stops after :data:`STOP_AFTER` runs in a row that
did not finish (:data:`HARD`; points beyond are "not run"). Each point is classified, first match wins:

* ``blowup`` — non-finite velocities, a neighbour-grid overflow, a crashed process;
* ``leak``   — the solver's wall-leak stop (a fluid particle left the fluid region: past
  the first layer of wall particles);
* ``dt``     — Δt collapse: Δt below 1 % of the first Δt, or no end within 5× the expected
  step count;
* ``timeout``— no result within the wall-time limit of a point (``--timeout``);
* ``stall``  — the front did not reach the end position within 3× the lumped time;
* ``density``— the run finished but the mean bulk density error ⟨|ρ/ρ0 − 1|⟩ passed 1 %
  in some diagnostics row (sph.diagnostics; the particle-wise maximum is reported too);
* ``ok``     — none of these.

The x(t) RMS error against the lumped curve is reported for every finished point. The
edge of a row is the last passing pressure before the first failure. The margin of the
shipped defaults (``water_300um.toml``: its spacing and pressure, cfl 0.25) is stated in
pressure (edge / default at the default spacing and cfl), in spacing (coarsest and finest
passing spacing at the default pressure) and in cfl; the example cases (:data:`SHIPPED`) are
also run once as shipped (full fill, rows "shipped"). Writes ``sph_failure_map.csv``
(every point), ``sph_failure_edges.csv`` (one row per spacing × cfl × c0 rule),
``sph_failure_margin.json`` and ``sph_failure_map.png`` (one panel per cfl and c0 rule).

    python pipelines/sph_failure_map.py [--quick] [--out results/bench] [--timeout 1200] [--resume]

``--quick`` (a smoke test, ~30 s): two points at 30 µm (300 Pa at cfl 0.25, 1 MPa at cfl 1).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import numpy as np
import pandas as pd

from frontrheo.benchmarks.machine import machine
from sph.validation.channel_points import BASE_2D, CSV_COLUMNS, ROOT, derived_case, measure_point

FILL = ("1mm", "1.5mm")  # end_position, channel length
#: inlet gauge pressures ΔP [Pa], benign to harsh
PRESSURES = (300.0, 1e3, 1e4, 1e5, 1e6, 1e7)
#: (spacing [µm], cfl, c0 rule) rows of the map: "scene" is the scene's own sound speed
#: (sph.channel.scene: c0 = max(10 U_peak, sqrt(100 p_max/ρ0)) of each pressure), "fixed" keeps
#: the c0 it picks at the default pressure while ΔP rises (the thesis' setting)
ROWS = ((30.0, 0.25, "scene"), (30.0, 0.25, "fixed"), (75.0, 0.25, "scene"), (50.0, 0.25, "scene"),
        (30.0, 0.5, "scene"), (30.0, 1.0, "scene"), (20.0, 0.25, "scene"), (15.0, 0.25, "fixed"),
        (15.0, 0.25, "scene"), (15.0, 0.5, "scene"), (15.0, 1.0, "scene"))
#: pressures [Pa] of the fixed-c0 rows (finer: the edge is there)
FIXED_C0_PRESSURES = (300.0, 450.0, 600.0, 1e3, 1.5e3, 3e3, 1e4, 1e5)
#: the example cases as shipped, each run once unchanged ("shipped" rows of the CSV)
SHIPPED = ("water_300um.toml", "powerlaw_300um.toml")
QUICK_POINTS = ((30.0, 0.25, "scene", 300.0), (30.0, 1.0, "scene", 1e6))
MAP_COLUMNS = CSV_COLUMNS + ("c0_rule",)
#: mean bulk density error above which a finished run fails
DENSITY_LIMIT = 0.01
#: consecutive hard failures (a run that did not finish) after which a row's scan stops
STOP_AFTER = 2
HARD = ("blowup", "leak", "dt", "timeout", "stall")
DEFAULT_CFL = 0.25

STATUS_COLORS = {"ok": "tab:green", "density": "gold", "stall": "tab:purple", "dt": "tab:orange",
                 "leak": "tab:red", "blowup": "black", "timeout": "tab:brown"}


def defaults() -> dict:
    """The shipped defaults: spacing [µm] and pressure [Pa] of water_300um.toml, cfl."""
    from frontrheo.units import parse_quantity

    data = tomllib.loads(BASE_2D.read_text())
    return {"spacing_um": round(parse_quantity(data["spacing"], "length") * 1e6, 6),
            "pressure_Pa": parse_quantity(data["channel"]["pressure"], "pressure"),
            "cfl": float(data.get("solver", {}).get("cfl", DEFAULT_CFL))}


def classify(row: dict) -> str:
    """The point's status with the density criterion applied to finished runs."""
    if row["status"] == "ok" and row["density_error_mean_max"] > DENSITY_LIMIT:
        return "density"
    return row["status"]


def _case(ds: float, cfl: float, p: float, c0: float | None = None) -> dict:
    solver = {"cfl": cfl} if c0 is None else {"cfl": cfl, "sound_speed": f"{c0:.6g}m/s"}
    return derived_case(BASE_2D, model="sph2d", spacing=f"{ds:g}um", end_position=FILL[0],
                        channel__length=FILL[1], channel__pressure=f"{p:g}Pa",
                        **{f"solver__{k}": v for k, v in solver.items()})


def sound_speed(data: dict) -> float:
    """c0 [m/s] the channel scene uses for the case ``data`` (its own rule unless given)."""
    from sph.channel.case import parse_channel_case
    from sph.channel.scene import Channel

    return float(Channel.of_case(parse_channel_case(data)).sound_speed())


def point(ds: float, cfl: float, rule: str, p: float, workdir: Path, timeout: float, resume: bool) -> dict:
    name = f"ds{ds:g}um_cfl{cfl:g}_c0{rule}_p{p:g}Pa"
    default_p = defaults()["pressure_Pa"]
    data = _case(ds, cfl, p, None if rule == "scene" else sound_speed(_case(ds, cfl, default_p)))
    row = measure_point(name, data, workdir, timeout, resume, model="sph2d", spacing_um=ds, pressure_Pa=p,
                        cfl=cfl, sound_speed_m_s=sound_speed(data))
    row["status"] = classify(row)
    row["c0_rule"] = rule
    print(f"{name}: {row['status']} ({row['steps']} steps, {row['process_wall_s']:.3g} s, "
          f"c0 {row['sound_speed_m_s']:.3g} m/s, ⟨|Δρ|⟩max {row['density_error_mean_max']:.3g}, "
          f"RMS {row['rms_um']:.3g} µm) {row['error']}", flush=True)
    return row


def sweep(quick: bool, workdir: Path, timeout: float, resume: bool = False) -> pd.DataFrame:
    rows = []
    if quick:
        for ds, cfl, rule, p in QUICK_POINTS:
            rows.append(point(ds, cfl, rule, p, workdir, timeout, resume))
    else:
        for ds, cfl, rule in ROWS:
            failures = 0
            for p in PRESSURES if rule == "scene" else FIXED_C0_PRESSURES:
                if failures >= STOP_AFTER:
                    rows.append({**{c: math.nan for c in MAP_COLUMNS}, "model": "sph2d", "spacing_um": ds,
                                 "point": f"ds{ds:g}um_cfl{cfl:g}_c0{rule}_p{p:g}Pa", "pressure_Pa": p, "cfl": cfl,
                                 "c0_rule": rule, "status": "not run",
                                 "error": f"{STOP_AFTER} hard failures at lower pressure"})
                    continue
                r = point(ds, cfl, rule, p, workdir, timeout, resume)
                failures = failures + 1 if r["status"] in HARD else 0
                rows.append(r)
        for case in SHIPPED:
            rows.append(shipped(BASE_2D.parent / case, workdir, timeout, resume))
    return pd.DataFrame(rows, columns=list(MAP_COLUMNS))


def shipped(path: Path, workdir: Path, timeout: float, resume: bool) -> dict:
    """One run of the example case at ``path`` as shipped (c0 rule "shipped")."""
    from frontrheo.units import parse_quantity

    data = tomllib.loads(path.read_text())
    row = measure_point(f"shipped_{path.stem}", data, workdir, timeout, resume, model=data["model"],
                        spacing_um=round(parse_quantity(data["spacing"], "length") * 1e6, 6),
                        pressure_Pa=parse_quantity(data["channel"]["pressure"], "pressure"),
                        cfl=float(data.get("solver", {}).get("cfl", DEFAULT_CFL)),
                        sound_speed_m_s=sound_speed(data))
    row["status"] = classify(row)
    row["c0_rule"] = "shipped"
    print(f"{row['point']}: {row['status']} ({row['steps']} steps, {row['process_wall_s']:.3g} s, "
          f"⟨|Δρ|⟩max {row['density_error_mean_max']:.3g}, RMS {row['rms_um']:.3g} µm) {row['error']}", flush=True)
    return row


def edges(table: pd.DataFrame) -> pd.DataFrame:
    """Per (spacing, cfl): the last passing pressure before the first failure, and that failure."""
    out = []
    for (ds, cfl, rule), g in table[table["c0_rule"] != "shipped"].groupby(["spacing_um", "cfl", "c0_rule"],
                                                                            sort=False):
        g = g[g["status"] != "not run"].sort_values("pressure_Pa")
        bad = g[g["status"] != "ok"]
        first = bad.iloc[0] if len(bad) else None
        passing = g[(g["status"] == "ok") & (g["pressure_Pa"] < (first["pressure_Pa"] if first is not None else math.inf))]
        out.append({"spacing_um": ds, "cfl": cfl, "c0_rule": rule,
                    "edge_pressure_Pa": passing["pressure_Pa"].max() if len(passing) else math.nan,
                    "first_failure_Pa": math.nan if first is None else first["pressure_Pa"],
                    "first_failure": "none up to the largest pressure" if first is None else first["status"],
                    "largest_tested_Pa": g["pressure_Pa"].max()})
    return pd.DataFrame(out)


def margin(table: pd.DataFrame, edge: pd.DataFrame, d: dict) -> dict:
    """Where the shipped defaults sit against the measured edges."""
    m_shipped = {r.point: r.status for r in table[table["c0_rule"] == "shipped"].itertuples()}
    fixed = edge[(edge["c0_rule"] == "fixed") & (edge["spacing_um"] == d["spacing_um"]) & (edge["cfl"] == d["cfl"])]
    edge, table = edge[edge["c0_rule"] == "scene"], table[table["c0_rule"] == "scene"]
    at = edge[(edge["spacing_um"] == d["spacing_um"]) & (edge["cfl"] == d["cfl"])]
    m = {"defaults": d}
    if len(at):
        e = at.iloc[0]
        m["pressure_edge_Pa"] = e["edge_pressure_Pa"]
        m["pressure_edge_is_bound"] = bool(e["first_failure"].startswith("none"))
        m["pressure_margin_factor"] = e["edge_pressure_Pa"] / d["pressure_Pa"]
        m["first_failure_at_default_spacing"] = (f"none up to {e['largest_tested_Pa']:g} Pa"
                                                 if m["pressure_edge_is_bound"] else
                                                 f"{e['first_failure']} at {e['first_failure_Pa']:g} Pa")
    if len(fixed):
        e = fixed.iloc[0]
        m["fixed_c0_pressure_edge_Pa"] = e["edge_pressure_Pa"]
        m["fixed_c0_first_failure"] = f"{e['first_failure']} at {e['first_failure_Pa']:g} Pa"
    at_p = table[(table["pressure_Pa"] == d["pressure_Pa"]) & (table["cfl"] == d["cfl"])]
    ok = at_p[at_p["status"] == "ok"]["spacing_um"]
    m["spacings_tested_um"] = sorted(at_p["spacing_um"].unique().tolist())
    m["spacings_passing_um"] = sorted(ok.tolist())
    m["coarsest_passing_spacing_um"] = float(ok.max()) if len(ok) else math.nan
    m["spacing_margin_factor"] = float(ok.max() / d["spacing_um"]) if len(ok) else math.nan
    at_c = table[(table["pressure_Pa"] == d["pressure_Pa"]) & (table["spacing_um"] == d["spacing_um"])]
    okc = at_c[at_c["status"] == "ok"]["cfl"]
    m["cfl_passing"] = sorted(okc.tolist())
    m["cfl_margin_factor"] = float(okc.max() / d["cfl"]) if len(okc) else math.nan
    m["shipped_cases"] = m_shipped
    return m


def plot(table: pd.DataFrame, d: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(rule, cfl) for rule in ("scene", "fixed") for cfl in sorted(table["cfl"].unique())
              if ((table["c0_rule"] == rule) & (table["cfl"] == cfl)).any()]
    grid = table[table["c0_rule"] != "shipped"]
    spacings = sorted(grid["spacing_um"].unique(), reverse=True)  # coarse at the bottom
    level = {ds: k for k, ds in enumerate(spacings)}
    fig, axes = plt.subplots(1, len(panels), figsize=(3.9 * len(panels), 4.2), squeeze=False, sharey=True)
    for ax, (rule, cfl) in zip(axes[0], panels):
        g = grid[(grid["c0_rule"] == rule) & (grid["cfl"] == cfl)]
        y = g["spacing_um"].map(level)
        for status, color in STATUS_COLORS.items():
            s = g["status"] == status
            if s.any():
                ax.scatter(g["pressure_Pa"][s], y[s], s=260, marker="s", color=color, label=status, edgecolor="k")
        s = g["status"] == "not run"
        if s.any():
            ax.scatter(g["pressure_Pa"][s], y[s], s=260, marker="s", facecolor="none", edgecolor="grey",
                       label="not run")
        for r, yi in zip(g.itertuples(), y):
            if np.isfinite(r.rms_um):
                ax.annotate(f"{r.rms_um:.0f}", (r.pressure_Pa, yi), fontsize=6, ha="center", va="center")
        if cfl == d["cfl"] and rule == "scene" and d["spacing_um"] in level:
            ax.scatter([d["pressure_Pa"]], [level[d["spacing_um"]] + 0.35], marker="*", s=160, color="white",
                       edgecolor="k", zorder=4, label="shipped default")
        ax.set(xscale="log", xlabel="inlet pressure ΔP [Pa]", ylim=(-0.6, len(spacings) - 0.4),
               title=f"cfl = {cfl:g}, " + ("the scene's c0" if rule == "scene" else "c0 fixed at its 300 Pa value"))
        ax.set_title(ax.get_title(), fontsize=9)
        ax.grid(True, which="major", alpha=0.3)
    axes[0][0].set_yticks(range(len(spacings)), [f"{ds:g}" for ds in spacings])
    axes[0][0].set_ylabel("particle spacing [µm]")
    handles = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(handles.values(), handles.keys(), fontsize=7, loc="lower right", ncol=len(handles), markerscale=0.6)
    ship = table[table["c0_rule"] == "shipped"]
    if len(ship):
        fig.text(0.01, 0.01, "example cases as shipped: " + "; ".join(
            f"{r.point.removeprefix('shipped_')} ({r.spacing_um:g} µm, {r.pressure_Pa:g} Pa): {r.status}"
            for r in ship.itertuples()), fontsize=7)
    fig.suptitle(title + " — numbers: x(t) RMS against the lumped curve [µm]", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 0.94))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke test: two points at 30 µm")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench"))
    ap.add_argument("--timeout", type=float, default=1200.0,
                    help="wall-time limit of one point [s] (the shipped power law takes ~10 min)")
    ap.add_argument("--resume", action="store_true", help="keep the points already run (same case file)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = sweep(args.quick, out / "sph_failure_map_runs", args.timeout, args.resume)
    table.to_csv(out / "sph_failure_map.csv", index=False, float_format="%.6g")
    edge = edges(table)
    edge.to_csv(out / "sph_failure_edges.csv", index=False, float_format="%.6g")
    d = defaults()
    m = margin(table, edge, d)
    where = machine() + " when written"
    m["machine"] = where
    (out / "sph_failure_margin.json").write_text(json.dumps(m, indent=1, default=float))
    plot(table, d, out / "sph_failure_map.png",
         f"channel scene sph2d, water 300 µm × 1 mm, fill to {FILL[0]} — {where}")
    print(table[["point", "status", "steps", "process_wall_s", "density_error_mean_max", "density_error_max_max",
                 "rms_um", "error"]].to_string(index=False, float_format="%.4g"))
    print(edge.to_string(index=False))
    print(json.dumps(m, indent=1, default=float))
    print(f"written {out}/sph_failure_map.csv, sph_failure_edges.csv, sph_failure_margin.json, sph_failure_map.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
