"""Speed against accuracy of the channel scene's fidelities: lumped, sph2d, sph3d.

The water case of ``sph/cases/channel/water_300um.toml`` (300 µm × 1 mm channel behind a
2 cm × 250 µm tube, ΔP = 300 Pa, θ = 70°), cut to a short channel (:data:`END`), is run
with ``model = "lumped"``, ``sph2d`` at the spacings of :data:`SPACINGS_2D` and ``sph3d``
(``water_300um_3d.toml``) at :data:`SPACINGS_3D`. Each point is one ``sph`` process
(:func:`run_point`: failures are recorded, not raised) at ``nice`` 10. For every point:

* particles (fluid + wall), steps, wall time of the solver loop and of the whole process [s]
  (Taichi start-up and kernel compilation included);
* the front x(t) (run.h5 ``/trace/x_m``, the leading edge as the base cases' ``[output]
  front`` says) against the lumped curve of the same
  fidelity (sph.lumped: f = 1 for the 2-D slice, f(α) in 3D, the case's tube and p_c):
  RMS error [µm] and R² over every trace sample, and the same for the volume front
  (``/trace/x_volume_m``, the column length of a flat front);
* η from the trace through :func:`frontrheo.analysis.analyze_trace` (frontrheo.compare's
  setup: a "sph-2d" slice is analysed as an infinitely wide channel) and its error
  against the case's η (1 mPa·s) [%], from the leading edge and from the volume front.

The lumped point is compared with its own curve (zero error by construction, a check of the
pipeline), so it is left out of the Pareto front, which is that of the SPH points. Writes
``sph_speed_accuracy.csv`` (every point) and ``sph_speed_accuracy.png``
(x(t) RMS error and |η error| against solver wall time; filled: leading edge, hollow: volume
front; the SPH points' Pareto front of the leading edge marked).

    python pipelines/sph_speed_accuracy.py [--quick] [--out results/bench] [--timeout 900] [--resume]

``--quick`` (a smoke test, ~20 s): lumped and one coarse sph2d point on a 1 mm fill.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "pipelines"))

CASES = ROOT / "sph" / "cases" / "channel"
BASE_2D = CASES / "water_300um.toml"
BASE_3D = CASES / "water_300um_3d.toml"
#: fill length of every point (end_position, channel length)
END = ("2mm", "2.5mm")
QUICK_END = ("1mm", "1.5mm")
SPACINGS_2D = ("30um", "20um", "15um", "10um", "7.5um")
SPACINGS_3D = ("50um",)
QUICK_SPACINGS_2D = ("30um",)
#: a point's process gets this many times its expected step count before it counts as a Δt collapse
STEP_BUDGET_FACTOR = 5.0
#: Δt below this fraction of the first Δt: a Δt collapse
DT_COLLAPSE = 0.01

CSV_COLUMNS = ("point", "model", "spacing_um", "pressure_Pa", "cfl", "status", "error", "n_fluid", "n_wall",
               "n_particles", "steps", "solver_wall_s", "process_wall_s", "dt_first_s", "dt_min_s",
               "t_end_s", "x_end_mm", "rms_um", "r2", "rms_volume_um", "r2_volume", "eta_mPa_s",
               "eta_err_pct", "eta_volume_mPa_s", "eta_volume_err_pct", "density_error_mean_max",
               "density_error_max_p50", "density_error_max_max",
               "guard_particles_max", "sound_speed_m_s", "end_reason")


# ---------------------------------------------------------------------------------- cases
def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


def case_text(data: dict, title: str) -> str:
    """A channel case (top-level keys and one level of tables) as TOML."""
    lines = [f"# {title}"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def derived_case(base: Path, **changes) -> dict:
    """``base`` (a case file) with ``changes``: top-level keys, or ``table__key`` for keys
    of a table (``channel__pressure="600Pa"``, ``solver__cfl=0.5``)."""
    data = tomllib.loads(base.read_text())
    for key, value in changes.items():
        table, _, name = key.rpartition("__")
        target = data.setdefault(table, {}) if table else data
        target[name] = value
    return data


# ---------------------------------------------------------------------------------- one run
class _Stop(Exception):
    """The step budget is spent or Δt collapsed (raised from the progress callback)."""


class _Monitor:
    """Progress callback of ChannelSimulation.run: first and smallest Δt [s]; stops the run
    when Δt < DT_COLLAPSE × the first one or after ``budget`` steps."""

    def __init__(self, budget: int):
        self.budget = budget
        self.dt_first = math.nan
        self.dt_min = math.inf

    def __call__(self, t: float, dt: float, steps: int) -> None:
        if steps == 1:
            self.dt_first = dt
        self.dt_min = min(self.dt_min, dt)
        if dt < DT_COLLAPSE * self.dt_first:
            raise _Stop(f"dt collapse: {dt:.3g} s < {DT_COLLAPSE:g} × the first {self.dt_first:.3g} s "
                        f"at t = {t:.4g} s (step {steps})")
        if steps >= self.budget:
            raise _Stop(f"dt collapse: step budget {self.budget} spent at t = {t:.4g} s")


def worker(case_path: Path, output: Path) -> dict:
    """Run one case in this process (``--worker``) and return its status record."""
    from sph.case import load_case
    from sph.models import TIME_CAP, ChannelSimulation, run_channel
    from sph.solver import SolverError

    case = load_case(case_path)
    if case.model == "lumped":
        s = run_channel(case, output)
        return {"status": "ok", "error": "", "steps": 0, "dt_first_s": math.nan, "dt_min_s": math.nan,
                "end_reason": "lumped"}
    from sph.cli import init_taichi

    init_taichi("cpu", case.solver.precision, quiet=True)
    sim = ChannelSimulation(case)
    dt0 = case.solver.cfl * sim.config.h / sim.config.c0
    span = (case.end_time - sim.scene.t0) if case.end_time is not None else TIME_CAP * (sim.scene.t_end - sim.scene.t0)
    monitor = _Monitor(int(STEP_BUDGET_FACTOR * span / dt0) + 100)
    record = {"steps": 0, "error": "", "end_reason": ""}
    try:
        s = sim.run(output, monitor)
        record.update(status="stall" if s["end_reason"].startswith("time cap") else "ok",
                      steps=s["steps"], end_reason=s["end_reason"])
    except _Stop as exc:
        record.update(status="dt", error=str(exc), steps=sim.solver.steps)
    except SolverError as exc:
        msg = str(exc)
        record.update(status="leak" if "left the fluid region" in msg else "blowup", error=msg,
                      steps=sim.solver.steps)
    except (FloatingPointError, OverflowError, ValueError) as exc:
        record.update(status="blowup", error=f"{type(exc).__name__}: {exc}", steps=sim.solver.steps)
    finally:
        output.with_name(output.name + ".partial").unlink(missing_ok=True)
    record.update(dt_first_s=monitor.dt_first, dt_min_s=monitor.dt_min if monitor.dt_min < math.inf else math.nan,
                  n_fluid=int(sim.parameters["n_fluid"]), n_wall=int(sim.parameters["n_wall"]))
    return record


def run_point(name: str, data: dict, workdir: Path, timeout: float, resume: bool = False) -> dict:
    """Write ``data`` as ``workdir/NAME.toml``, run it in a ``nice -n 10`` subprocess
    (``--worker``) and return its record plus ``process_wall_s`` [s] and ``run_h5`` (the
    run file, or None). A timeout or a crash is a record too (status "timeout" / "blowup").
    The record is kept as ``workdir/NAME.json``; with ``resume`` a point whose case file and
    record are already there, unchanged, is not run again."""
    workdir.mkdir(parents=True, exist_ok=True)
    case, out, kept = workdir / f"{name}.toml", workdir / f"{name}.h5", workdir / f"{name}.json"
    text = case_text(data, f"{name} (pipelines/sph_speed_accuracy.py)")
    if resume and kept.is_file() and case.is_file() and case.read_text() == text:
        record = json.loads(kept.read_text())
        if record["run_h5"] is None or Path(record["run_h5"]).is_file():
            return record
    case.write_text(text)
    out.unlink(missing_ok=True)
    cmd = ["nice", "-n", "10", sys.executable, str(Path(__file__).resolve()), "--worker", str(case), str(out)]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=timeout)
    except subprocess.TimeoutExpired:
        record = {"status": "timeout", "error": f"no result within {timeout:g} s of wall time"}
    else:
        last = r.stdout.strip().splitlines()[-1:] if r.stdout.strip() else []
        try:
            record = json.loads(last[0]) if r.returncode == 0 and last else None
        except json.JSONDecodeError:
            record = None
        if record is None:
            err = (r.stderr.strip().splitlines() or ["no output"])[-1]
            record = {"status": "blowup", "error": f"process exit {r.returncode}: {err}"}
    record["process_wall_s"] = time.perf_counter() - t0
    record["run_h5"] = str(out) if out.is_file() else None
    kept.write_text(json.dumps(record))
    return record


# ---------------------------------------------------------------------------------- scoring
def _quality(data, model) -> tuple[float, float]:
    """RMS error [m] and R² of ``data`` against ``model`` (frontrheo's fit_quality)."""
    from frontrheo.fitting import fit_quality

    r2, mse = fit_quality(np.asarray(data, float), np.asarray(model, float))
    return math.sqrt(mse), r2


def _eta(trace, setup) -> float:
    """η [Pa·s] of :func:`frontrheo.analysis.analyze_trace`'s Newtonian fit (NaN: none)."""
    from frontrheo.analysis import analyze_trace, trace_summary

    eta = trace_summary(analyze_trace(trace, setup)).get("eta_Pa_s")
    return math.nan if eta is None else float(eta)


def score(run_h5: str) -> dict:
    """Accuracy and diagnostics of a finished run: x(t) against the lumped curve of its
    fidelity, η from frontrheo, density error and Δt from /diagnostics."""
    import h5py

    from frontrheo.compare import analysis_setup
    from frontrheo.runfile import read_run
    from sph import lumped

    run = read_run(run_h5)
    K, n = run.K_n
    eta_true = K if n == 1.0 else math.nan  # the case's η [Pa·s] (no η error for a power law)
    with h5py.File(run_h5, "r") as f:
        a = dict(f.attrs)
        xv = f["trace/x_volume_m"][()] if "trace/x_volume_m" in f else None
        diag = {k: f["diagnostics"][k][()] for k in ("density_error_mean", "density_error_max", "guard_particles",
                                                       "dt_s")} if "diagnostics" in f else None
    x_ref = lumped.front(run.t_s, float(a["drive_Pa"]), K, n, run.setup().channel, run.tube,
                         run.generator == "sph-2d")
    rms, r2 = _quality(run.x_m, x_ref)
    rms_v, r2_v = _quality(xv, x_ref) if xv is not None else (math.nan, math.nan)
    setup = analysis_setup(run)
    eta = _eta(run.trace(), setup)
    eta_v = _eta(replace(run.trace(), x=xv), setup) if xv is not None else math.nan
    row = {"t_end_s": float(run.t_s[-1]), "x_end_mm": float(run.x_m[-1]) * 1e3, "rms_um": rms * 1e6, "r2": r2,
           "rms_volume_um": rms_v * 1e6, "r2_volume": r2_v,
           "eta_mPa_s": eta * 1e3, "eta_err_pct": (eta / eta_true - 1.0) * 100.0,
           "eta_volume_mPa_s": eta_v * 1e3, "eta_volume_err_pct": (eta_v / eta_true - 1.0) * 100.0,
           "solver_wall_s": float(a["wall_time_s"]),
           "sound_speed_m_s": float(a.get("sound_speed_m_per_s", math.nan))}
    if diag is not None:
        dmax = diag["density_error_max"][np.isfinite(diag["density_error_max"])]
        row.update(density_error_mean_max=float(np.nanmax(diag["density_error_mean"])),
                   density_error_max_p50=float(np.median(dmax)), density_error_max_max=float(dmax.max()),
                   guard_particles_max=float(np.max(diag["guard_particles"])))
    return row


def measure_point(name: str, data: dict, workdir: Path, timeout: float, resume: bool = False, **labels) -> dict:
    """Run (:func:`run_point`) and score one point: a CSV row (:data:`CSV_COLUMNS`)."""
    rec = run_point(name, data, workdir, timeout, resume)
    row = {"point": name, **labels, **{k: v for k, v in rec.items() if k != "run_h5"}}
    if "n_fluid" in row:
        row["n_particles"] = row["n_fluid"] + row["n_wall"]
    if rec["run_h5"] is not None:
        row.update(score(rec["run_h5"]))
        if data["model"] == "lumped":
            row.update(n_fluid=0, n_wall=0, n_particles=0)
    return {c: row.get(c, math.nan) for c in CSV_COLUMNS}


def pareto(time_s: np.ndarray, error: np.ndarray) -> np.ndarray:
    """True for the points no other point beats in both wall time (lower) and error (lower)."""
    ok = np.isfinite(time_s) & np.isfinite(error)
    return np.array([ok[i] and not np.any(ok & (time_s <= time_s[i]) & (error <= error[i])
                                         & ((time_s < time_s[i]) | (error < error[i])))
                     for i in range(len(time_s))])


def machine() -> str:
    """CPU model, core count and the load now (when the table is written: with ``--resume``
    not the load the kept points were measured at), for the record."""
    import os

    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} when written"


# ---------------------------------------------------------------------------------- sweep
def plan(quick: bool) -> list[tuple[str, dict, dict]]:
    """(name, case data, labels) of every point."""
    end, length = QUICK_END if quick else END
    common = dict(end_position=end, channel__length=length)
    points = [("lumped", derived_case(BASE_2D, model="lumped", **common), {"model": "lumped"})]
    for ds in QUICK_SPACINGS_2D if quick else SPACINGS_2D:
        points.append((f"sph2d_{ds}", derived_case(BASE_2D, model="sph2d", spacing=ds, **common),
                       {"model": "sph2d", "spacing_um": float(ds[:-2])}))
    for ds in () if quick else SPACINGS_3D:
        points.append((f"sph3d_{ds}", derived_case(BASE_3D, model="sph3d", spacing=ds, **common),
                       {"model": "sph3d", "spacing_um": float(ds[:-2])}))
    base = tomllib.loads(BASE_2D.read_text())
    for _, data, labels in points:
        labels.update(pressure_Pa=float(base["channel"]["pressure"][:-2]),
                      cfl=float(data.get("solver", {}).get("cfl", 0.25)))
    return points


COLORS = {"lumped": "tab:grey", "sph2d": "tab:blue", "sph3d": "tab:red"}


def plot(table: pd.DataFrame, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    t = table.copy()
    t["eta_abs_err_pct"] = t["eta_err_pct"].abs()
    t["eta_volume_abs_err_pct"] = t["eta_volume_err_pct"].abs()
    for ax, col, vcol, label in ((axes[0], "rms_um", "rms_volume_um", "x(t) RMS error vs lumped [µm]"),
                                 (axes[1], "eta_abs_err_pct", "eta_volume_abs_err_pct", "|η error| [%]")):
        ok = t[np.isfinite(t[col]) & np.isfinite(t["solver_wall_s"])]
        # zero error (the lumped point) drawn at a floor so that it shows on a log axis
        values = pd.concat([ok[col], ok[vcol]])
        floor = float(values[values > 0].min()) / 10 if (values > 0).any() else 1e-3
        y = ok[col].clip(lower=floor)
        x = ok["solver_wall_s"].clip(lower=1e-4)
        for k, ((_, r), xi, yi) in enumerate(zip(ok.iterrows(), x, y)):
            ax.scatter(xi, yi, color=COLORS[r["model"]], s=40, zorder=3)
            if np.isfinite(r[vcol]):
                ax.scatter(xi, max(r[vcol], floor), facecolor="none", edgecolor=COLORS[r["model"]], s=40, zorder=3)
            lab = r["model"] if r["model"] == "lumped" else f"{r['spacing_um']:g} µm"
            ax.annotate(lab + (" (0)" if r[col] == 0 else ""), (xi, yi), fontsize=7,
                        xytext=(5, 4 if k % 2 else -10), textcoords="offset points")
        front = pareto(np.where(ok["model"] != "lumped", x, np.nan), y.to_numpy())
        order = np.argsort(x.to_numpy()[front])
        ax.step(x.to_numpy()[front][order], y.to_numpy()[front][order], where="post", color="k", lw=1, ls="--",
                label="Pareto front (leading edge)")
        ax.scatter(x.to_numpy()[front], y.to_numpy()[front], facecolor="none", edgecolor="k", s=130, zorder=4)
        ax.set(xscale="log", yscale="log", xlabel="solver wall time [s]", ylabel=label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].scatter([], [], color="k", label="leading edge (run.h5 /trace)")
    axes[0].scatter([], [], facecolor="none", edgecolor="k", label="volume front")
    for model, color in COLORS.items():
        axes[0].scatter([], [], color=color, label=model)
    axes[0].legend(fontsize=7)
    failed = table[table["status"] != "ok"]
    if len(failed):
        fig.text(0.01, 0.01, "not on the chart: " + "; ".join(f"{r.point} ({r.status})" for r in failed.itertuples()),
                 fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke test: lumped + one coarse sph2d point")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench"))
    ap.add_argument("--timeout", type=float, default=900.0, help="wall-time limit of one point [s]")
    ap.add_argument("--resume", action="store_true", help="keep the points already run (same case file)")
    ap.add_argument("--worker", nargs=2, metavar=("CASE", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(Path(args.worker[0]), Path(args.worker[1]))))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, data, labels in plan(args.quick):
        row = measure_point(name, data, out / "sph_speed_accuracy_runs", args.timeout, args.resume, **labels)
        print(f"{name}: {row['status']}, {row['n_particles']} particles, {row['steps']} steps, "
              f"{row['solver_wall_s']:.3g} s solver / {row['process_wall_s']:.3g} s process, RMS {row['rms_um']:.3g} µm, "
              f"R² {row['r2']:.5f}, η error {row['eta_err_pct']:.3g} % {row['error']}", flush=True)
        rows.append(row)
    table = pd.DataFrame(rows, columns=list(CSV_COLUMNS))
    sph = (table["model"] != "lumped").to_numpy()
    table["pareto"] = pareto(np.where(sph, table["solver_wall_s"], np.nan), table["rms_um"].to_numpy(float))
    table.to_csv(out / "sph_speed_accuracy.csv", index=False, float_format="%.6g")
    where = machine()
    end = QUICK_END[0] if args.quick else END[0]
    plot(table, out / "sph_speed_accuracy.png",
         f"channel scene, water 300 µm × 1 mm, 300 Pa, fill to {end} — {where}")
    print(table[["point", "status", "n_particles", "steps", "solver_wall_s", "process_wall_s", "rms_um", "r2",
                 "rms_volume_um", "eta_err_pct", "eta_volume_err_pct", "pareto"]].to_string(index=False, float_format="%.4g"))
    print(f"machine: {where}")
    print(f"written {out}/sph_speed_accuracy.csv, sph_speed_accuracy.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
