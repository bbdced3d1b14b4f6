"""One point of the channel scene's speed and accuracy: a case derived from a shipped one, run
in a ``nice``-d process of its own (failures recorded, not raised) and scored against the lumped
curve of its fidelity and frontrheo's η. ``pipelines/sph_speed_accuracy.py`` and
``pipelines/sph_failure_map.py`` measure their points with :func:`measure_point`.

    python -m sph.validation.channel_points CASE OUT    # one point's process: prints its record
"""
from __future__ import annotations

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

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "sph" / "cases" / "channel"
BASE_2D = CASES / "water_300um.toml"
BASE_3D = CASES / "water_300um_3d.toml"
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
    """Run one case in this process (the point's process: this module's ``__main__``) and return
    its status record."""
    from sph.case import load_case
    from sph.channel.simulation import ChannelSimulation, run_channel
    from sph.errors import SolverError

    case = load_case(case_path)
    if case.model == "lumped":
        s = run_channel(case, output)
        return {"status": "ok", "error": "", "steps": 0, "dt_first_s": math.nan, "dt_min_s": math.nan,
                "end_reason": "lumped"}
    from sph.runtime import init_taichi

    init_taichi("cpu", case.solver.precision, quiet=True)
    sim = ChannelSimulation(case)
    dt0 = case.solver.cfl * sim.config.h / sim.config.c0
    span = sim.schedule.end
    monitor = _Monitor(int(STEP_BUDGET_FACTOR * span / dt0) + 100)
    record = {"steps": 0, "error": "", "end_reason": ""}
    try:
        s = sim.write(output, monitor)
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
    (:func:`worker`) and return its record plus ``process_wall_s`` [s] and ``run_h5`` (the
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
    cmd = ["nice", "-n", "10", sys.executable, "-m", "sph.validation.channel_points", str(case), str(out)]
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
    from sph.channel import lumped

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


if __name__ == "__main__":
    print(json.dumps(worker(Path(sys.argv[1]), Path(sys.argv[2]))))
