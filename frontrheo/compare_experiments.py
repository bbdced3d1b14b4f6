"""The experiments of ``frontrheo compare``: their front tables (front.csv of ``analyze`` or
``batch`` results) and the setup each was recorded at (the ``inputs`` of the summary.json
beside it), at which its rheology is analysed: an experiment's η (or K, n) is the liquid's at
its own drive, not at the run's. Where that setup differs from the run's a note says so."""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .config import Setup
from .errors import RunFileError, SetupError
from .runfile import check_filling
from .theory import Tube


@dataclass(frozen=True)
class Experiment:
    """One recording's front table (t_s, x_mm[, x_err_mm]), the setup to analyse it at, and
    what of its recorded setup differs from the run's (None: no summary.json, analysed at the
    run's setup)."""

    front: pd.DataFrame
    setup: Setup
    differences: list[str] | None
    own: str | None = None  # what its own analyze read, where it modelled the inertia compare leaves out

    @property
    def setup_label(self) -> str:
        """The estimates table's ``setup``: "recorded" where it differs from the run's, else "run"."""
        if self.differences is None:
            return "run (no record)"
        return "recorded" if self.differences else "run"


def read_experiments(paths, group: str | None, run_setup: Setup) -> dict[str, Experiment]:
    """name -> :class:`Experiment` of every recording given (``analyze`` or ``batch`` folders,
    front.csv files), each at its recorded setup with ``run_setup``'s analysis settings."""
    experiments: dict[str, Experiment] = {}
    for p in map(Path, paths):
        for name, csv in _front_files(p, group):
            front = _read_front(csv)
            summary = csv.parent / "summary.json"
            if summary.is_file():
                document = _summary(summary)
                setup = recorded_setup(document["inputs"], run_setup, summary)
                experiment = Experiment(front, setup, setup_differences(setup, run_setup),
                                        _own_estimate(document) if setup.front_model == "quasi-steady" else None)
            else:
                experiment = Experiment(front, run_setup, None)
            experiments[name if name not in experiments else str(csv)] = experiment
    return experiments


def setup_notes(experiments: dict[str, Experiment]) -> list[str]:
    """A note per experiment recorded at another setup than the run's, one for those without a
    recorded setup."""
    notes = [f"{name}: recorded with {', '.join(e.differences)}; its η (or K, n) is analysed at its recorded "
             "setup, and its front compared with the run's theory and trace, of another setup"
             for name, e in experiments.items() if e.differences]
    notes += [f"{name}: analysed in the quasi-steady model, as the run is; its own analyze, with the liquid's "
              f"inertia, read {e.own}" for name, e in experiments.items() if e.own]
    bare = [name for name, e in experiments.items() if e.differences is None]
    if bare:
        notes.append(f"{', '.join(bare)}: no summary.json beside the front table: analysed at the run's setup")
    return notes


def recorded_setup(inputs: dict, setup: Setup, source) -> Setup:
    """``setup`` (the run's, as experiments are analysed: its front model, segment, real
    channel) with the geometry and drive of ``inputs`` (a summary.json's: height, width,
    pressure, tubes, surface tension, contact angle); ``source`` names the file in errors."""
    try:
        theta, gamma = inputs.get("contact_angle_deg"), inputs.get("surface_tension_mN_m")
        return replace(setup, height=inputs["height_um"] * 1e-6, width=inputs["width_mm"] * 1e-3,
                       pressure=inputs.get("pressure_Pa"),
                       tubes=tuple(Tube(t["length_mm"] * 1e-3, t["radius_um"] * 1e-6) for t in inputs.get("tubes") or []),
                       surface_tension=None if gamma is None else gamma * 1e-3,
                       contact_angle=None if theta is None else float(np.radians(theta))).checked()
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise SetupError(f"{source}: its recorded setup does not read ({type(exc).__name__}: {exc})") from None


def setup_differences(recorded: Setup, run: Setup) -> list[str]:
    """What of the geometry and drive differs between an experiment's recorded setup and the
    run's, each as 'quantity recorded (run: value)' with its unit."""
    def opt(v, k, unit):
        return "none" if v is None else f"{v * k:.4g} {unit}"

    shown = [("height", lambda s: f"{s.height * 1e6:.4g} µm"), ("width", lambda s: f"{s.width * 1e3:.4g} mm"),
             ("ΔP", lambda s: opt(s.pressure, 1, "Pa")),
             ("tubes", lambda s: " + ".join(f"{t.length * 1e3:.4g} mm × {t.radius * 1e6:.4g} µm"
                                            for t in s.tubes) or "none"),
             ("surface tension", lambda s: opt(s.surface_tension, 1e3, "mN/m")),
             ("contact angle", lambda s: opt(s.contact_angle, 180 / np.pi, "°")),
             ("drive ΔP + p_c", lambda s: opt(s.drive, 1, "Pa"))]
    return [f"{name} {show(recorded)} (run: {show(run)})" for name, show in shown if show(recorded) != show(run)]


def _summary(path: Path) -> dict:
    """An analyze summary.json, with its ``inputs``."""
    try:
        document = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        document = None
    if not isinstance(document, dict) or not isinstance(document.get("inputs"), dict):
        raise SetupError(f"{path}: not a readable analyze summary (JSON with 'inputs')")
    return document


def _own_estimate(summary: dict) -> str | None:
    """What an analyze summary read, where it modelled the liquid's inertia: "newtonian η = … mPa·s"
    or "power law K = … Pa·sⁿ, n = …"; None where it did not."""
    try:
        if not summary.get("inertia_modelled"):
            return None
        if summary["fluid"] == "newtonian":
            return f"newtonian η = {summary['eta_Pa_s'] * 1e3:.4f} mPa·s"
        return f"power law K = {summary['K_Pa_sn']:.4g} Pa·sⁿ, n = {summary['n']:.4f}"
    except (KeyError, TypeError):
        return None


def _read_front(csv: Path) -> pd.DataFrame:
    """An experiment's front table: numeric t_s, x_mm (and x_err_mm), at least 5 rows,
    times increasing, a front that advances."""
    try:
        front = pd.read_csv(csv)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise SetupError(f"{csv}: not a readable CSV table ({type(exc).__name__})") from None
    missing = {"t_s", "x_mm"} - set(front)
    if missing:
        raise SetupError(f"{csv}: not a front table (missing {', '.join(sorted(missing))})")
    for col in ("t_s", "x_mm", "x_err_mm"):
        if col in front:
            values = pd.to_numeric(front[col], errors="coerce")
            if not np.isfinite(values).all():
                raise SetupError(f"{csv}: column {col} holds {int((~np.isfinite(values)).sum())} values "
                                 "that are not finite numbers")
            front[col] = values.astype(float)
    if len(front) < 5:
        raise SetupError(f"{csv}: only {len(front)} front positions")
    if (np.diff(front["t_s"]) <= 0).any():
        raise SetupError(f"{csv}: t_s is not increasing")
    try:
        check_filling(front["x_mm"].to_numpy() * 1e-3)
    except RunFileError as exc:
        raise SetupError(f"{csv}: {str(exc).replace('/trace/x_m', 'x_mm')}") from None
    return front


def _front_files(p: Path, group: str | None) -> list[tuple[str, Path]]:
    if p.is_file() and p.suffix.lower() == ".csv":
        return [(p.parent.name if p.name == "front.csv" else p.stem, p)]
    if (p / "front.csv").is_file():
        return [(p.name, p / "front.csv")]
    if (p / "batch.csv").is_file():
        table = pd.read_csv(p / "batch.csv", keep_default_na=False)
        good = table[table["status"].isin(["ok", "current"])]
        groups = sorted(set(good["group"]))
        if group is None and len(groups) > 1:
            raise SetupError(f"{p}: a batch of several groups ({', '.join(groups)}): choose one with --group")
        chosen = good if group is None else good[good["group"] == group]
        if not len(chosen):
            raise SetupError(f"{p}: no successful recordings" + (f" in group {group!r}" if group else ""))
        return [(r, p / res / "front.csv") for r, res in zip(chosen["recording"], chosen["result"])]
    raise SetupError(f"{p}: not a front.csv, an analyze results folder or a batch folder")
