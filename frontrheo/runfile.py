"""run.h5: the contract between a simulator (``sph run``, the lumped model, ...) and frontrheo.

Layout (HDF5, h5py). Required::

    /trace/t_s            float64 [N]  time, strictly increasing [s]
    /trace/x_m            float64 [N]  front position from the channel inlet [m]
    root attributes
      height_m, width_m   channel height b and width w [m]
      pressure_Pa         imposed inlet gauge pressure ΔP [Pa]
      tube                JSON list of {"length_m", "radius_m"} (may be "[]")
      fluid               JSON object: "model" ("newtonian" or "power-law") with
                          "viscosity_Pa_s" (Newtonian) or "K_Pa_sn" and "n" (power law);
                          optional "density_kg_m3", "surface_tension_N_m",
                          "contact_angle_deg" (both or neither: the capillary pressure)
      generator           who made the trace, e.g. "sph-2d", "sph-3d", "lumped"
      version             the generator's version

Optional::

    /trace/x_err_m        one-sigma error of each position [m] (default 0)
    x0_m, t0_s            attributes: where and when the front starts, for the theory
                          (default x = 0 at t = 0: the front leaves the inlet at t = 0)
    video_path            attribute: a rendered video of the run (relative to the run.h5
                          folder, or absolute) — or —
    /video/frames         uint8 [frames, rows, cols] the rendered frames themselves
    video_fps             frames per second of the rendering (required with a video)
    video_t0_s            trace time of the rendering's frame 0 (default 0)
    video_inlet_offset_m  distance from the inlet to the frame's inlet-side edge (default 0)
    video_px_per_m        the rendering's scale, when known (default: from the channel walls,
                          as for a recording)
    front_model           attribute: "quasi-steady" (default: the lumped runs, an sph run with
                          the quasi-steady inlet) or "inertia": the trace carries the liquid's
                          inertia and the entrance losses of frontrheo.inertia's balance, from
                          rest at x0_m at t0_s (an sph run with the experiment's inlet)

Any other root attribute is kept in :attr:`RunFile.extra` (solver parameters, ...).
:func:`write_run` writes atomically (temporary file + rename); :func:`write_contract`
writes the contract into an already open file (for writers that stream their own data).
:func:`read_run` raises :class:`~frontrheo.errors.RunFileError` with a one-line reason.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import RunFileError, SetupError
from .results_folder import atomic_file
from .theory import Channel, Tube

REQUIRED_ATTRS = ("height_m", "width_m", "pressure_Pa", "tube", "fluid", "generator", "version")
FLUID_MODELS = {"newtonian": ("viscosity_Pa_s",), "power-law": ("K_Pa_sn", "n")}
#: the most trace samples (and video bytes) a run file may hold: more is refused before it is read
MAX_SAMPLES = 1_000_000
MAX_VIDEO_BYTES = 4 << 30
OPTIONAL_ATTRS = ("x0_m", "t0_s", "video_path", "video_fps", "video_t0_s", "video_inlet_offset_m",
                  "video_px_per_m", "front_model")
#: what a run's trace carries (attribute front_model)
RUN_FRONT_MODELS = ("quasi-steady", "inertia")


@dataclass(frozen=True)
class Rendering:
    """A rendered video of the run: ``path`` to a video file, or None when the frames are
    held in the file's ``/video/frames``; ``fps`` [1/s]; ``t0_s`` the trace time of frame 0
    [s]; ``inlet_offset_m`` [m]; ``px_per_m`` the scale when known [px/m]."""

    fps: float
    path: Path | None = None
    t0_s: float = 0.0
    inlet_offset_m: float = 0.0
    px_per_m: float | None = None


@dataclass(frozen=True)
class RunFile:
    """A simulated (or otherwise generated) front trace with the setup it belongs to, SI."""

    t_s: np.ndarray
    x_m: np.ndarray
    height_m: float
    width_m: float
    pressure_Pa: float
    tube: tuple[Tube, ...]
    fluid: dict[str, Any]
    generator: str
    version: str
    x_err_m: np.ndarray | None = None
    x0_m: float = 0.0
    t0_s: float = 0.0
    rendering: Rendering | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None
    front_model: str = "quasi-steady"

    def __post_init__(self):
        if self.front_model not in RUN_FRONT_MODELS:
            raise RunFileError(f"front_model must be one of {', '.join(RUN_FRONT_MODELS)}, got {self.front_model!r}")
        _check_trace(np.asarray(self.t_s, float), np.asarray(self.x_m, float), self.x_err_m)
        _check_fluid(self.fluid)
        Channel(self.height_m, self.width_m)  # validates the geometry (SetupError)
        if not math.isfinite(self.pressure_Pa):
            raise RunFileError(f"pressure_Pa must be finite, got {self.pressure_Pa!r}")

    @property
    def K_n(self) -> tuple[float, float]:
        """The fluid's power law (K [Pa·sⁿ], n); a Newtonian fluid is (η, 1)."""
        if self.fluid["model"] == "newtonian":
            return float(self.fluid["viscosity_Pa_s"]), 1.0
        return float(self.fluid["K_Pa_sn"]), float(self.fluid["n"])

    def setup(self, **overrides):
        """The :class:`~frontrheo.config.Setup` of this run (fluid model left to "auto",
        decided from the trace exactly as for a recording) in the front model its trace
        carries: quasi-steady (the lumped runs, an sph run with the quasi-steady inlet), or for
        ``front_model`` "inertia" "auto" at the fluid's density, as a recording (an sph run with
        the experiment's inlet); ``overrides`` replace fields."""
        from .config import Setup

        gamma, theta = self.fluid.get("surface_tension_N_m"), self.fluid.get("contact_angle_deg")
        kwargs = dict(height=self.height_m, width=self.width_m, pressure=self.pressure_Pa,
                      tubes=tuple(self.tube), surface_tension=gamma,
                      contact_angle=None if theta is None else math.radians(theta), front_model="quasi-steady")
        if self.front_model == "inertia":
            kwargs.update(front_model="auto", density=self.fluid.get("density_kg_m3"))
        kwargs.update(overrides)
        return Setup(**kwargs).checked()

    def trace(self):
        """The run's :class:`~frontrheo.kinematics.FrontTrace` (frame = sample index)."""
        from .kinematics import FrontTrace

        t = np.asarray(self.t_s, float)
        err = np.zeros_like(t) if self.x_err_m is None else np.asarray(self.x_err_m, float)
        return FrontTrace(np.arange(len(t)), t, np.asarray(self.x_m, float), err)


def write_contract(h5, run: RunFile) -> None:
    """Write ``run``'s datasets and attributes into an open ``h5py.File`` (or group)."""
    h5.create_dataset("trace/t_s", data=np.asarray(run.t_s, float))
    h5.create_dataset("trace/x_m", data=np.asarray(run.x_m, float))
    if run.x_err_m is not None:
        h5.create_dataset("trace/x_err_m", data=np.asarray(run.x_err_m, float))
    a = h5.attrs
    a["height_m"], a["width_m"], a["pressure_Pa"] = run.height_m, run.width_m, run.pressure_Pa
    a["tube"] = json.dumps([{"length_m": t.length, "radius_m": t.radius} for t in run.tube])
    a["fluid"] = json.dumps(run.fluid)
    a["generator"], a["version"] = run.generator, run.version
    a["x0_m"], a["t0_s"] = run.x0_m, run.t0_s
    a["front_model"] = run.front_model
    r = run.rendering
    if r is not None:
        a["video_fps"], a["video_t0_s"], a["video_inlet_offset_m"] = r.fps, r.t0_s, r.inlet_offset_m
        if r.px_per_m is not None:
            a["video_px_per_m"] = r.px_per_m
        if r.path is not None:
            a["video_path"] = str(r.path)
    for key, value in run.extra.items():
        a[key] = value if isinstance(value, (str, int, float, np.ndarray)) else json.dumps(value)


def write_run(path: str | Path, run: RunFile, frames: np.ndarray | None = None) -> Path:
    """Write ``run`` to ``path`` atomically; ``frames`` (uint8 [N, rows, cols]) stores the
    rendered video in ``/video/frames`` (then ``run.rendering`` must say its fps)."""
    import h5py

    path = Path(path)
    if frames is not None and run.rendering is None:
        raise RunFileError("storing video frames needs the run's rendering (fps, inlet offset)")
    def write(tmp: Path) -> None:
        with h5py.File(tmp, "w") as h5:
            write_contract(h5, run)
            if frames is not None:
                h5.create_dataset("video/frames", data=np.asarray(frames, np.uint8), compression="gzip")

    atomic_file(path, write)
    return path


def read_run(path: str | Path) -> RunFile:
    """Read and check a run.h5 file (see the module docstring for the contract)."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise RunFileError(f"{path}: no such run file")
    try:
        h5 = h5py.File(path, "r")
    except OSError:
        raise RunFileError(f"{path}: not a readable HDF5 file") from None
    with h5:
        missing = [k for k in REQUIRED_ATTRS if k not in h5.attrs]
        missing += [f"/trace/{k}" for k in ("t_s", "x_m") if f"trace/{k}" not in h5]
        scene = _plain(h5.attrs.get("scene", "channel"))
        if missing and scene != "channel":  # an sph run of another scene: no filling to read
            raise RunFileError(f"{path}: a {scene} run, not a channel filling: it has no front trace")
        if missing:
            raise RunFileError(f"{path}: missing {', '.join(missing)} (required: "
                               f"{', '.join(REQUIRED_ATTRS)}, /trace/t_s, /trace/x_m)")
        attrs = {k: _plain(v) for k, v in h5.attrs.items()}
        for name in ("trace/t_s", "trace/x_m", "trace/x_err_m"):
            if name in h5:
                _check_dataset(h5[name], name, path)
        t, x = h5["trace/t_s"][()], h5["trace/x_m"][()]
        err = h5["trace/x_err_m"][()] if "trace/x_err_m" in h5 else None
        holds_frames = "video/frames" in h5
        if holds_frames:
            _check_frames(h5["video/frames"], path)
    try:
        tube = tuple(Tube(float(d["length_m"]), float(d["radius_m"])) for d in _json(attrs, "tube", path))
        rendering = _rendering(attrs, holds_frames, path)
        known = set(REQUIRED_ATTRS) | set(OPTIONAL_ATTRS)
        run = RunFile(np.asarray(t, float), np.asarray(x, float), float(attrs["height_m"]),
                       float(attrs["width_m"]), float(attrs["pressure_Pa"]), tube, _json(attrs, "fluid", path),
                       str(attrs["generator"]), str(attrs["version"]), err, float(attrs.get("x0_m", 0.0)),
                       float(attrs.get("t0_s", 0.0)), rendering,
                       {k: v for k, v in attrs.items() if k not in known}, path,
                       str(attrs.get("front_model", "quasi-steady")))
        check_filling(run.x_m)
        return run
    except (RunFileError, SetupError) as exc:
        raise RunFileError(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise RunFileError(f"{path}: malformed attribute ({type(exc).__name__}: {exc})") from None


def read_video_frames(path: str | Path) -> np.ndarray:
    """The rendered frames held in a run file's ``/video/frames`` (uint8 [N, rows, cols])."""
    import h5py

    with h5py.File(path, "r") as h5:
        if "video/frames" not in h5:
            raise RunFileError(f"{path}: holds no /video/frames")
        _check_frames(h5["video/frames"], path)
        return h5["video/frames"][()]


def _check_dataset(ds, name: str, path: Path) -> None:
    """A trace dataset must be a 1-D array of numbers of a size that can be analysed."""
    import h5py

    if not isinstance(ds, h5py.Dataset) or ds.dtype.kind not in "fiu" or len(ds.shape) != 1:
        raise RunFileError(f"{path}: /{name} must be a 1-D array of numbers, got "
                           f"{getattr(ds, 'shape', '?')} {getattr(ds, 'dtype', type(ds).__name__)}")
    if ds.shape[0] > MAX_SAMPLES:
        raise RunFileError(f"{path}: /{name} holds {ds.shape[0]:,} samples, more than the {MAX_SAMPLES:,} "
                           "frontrheo analyses: write the trace at a coarser interval")


def _check_frames(ds, path: Path) -> None:
    """Stored video frames must be uint8 [frames, rows, cols] of a size that fits in memory."""
    import h5py

    if not isinstance(ds, h5py.Dataset) or ds.dtype != np.uint8 or len(ds.shape) != 3 or min(ds.shape) < 1:
        raise RunFileError(f"{path}: /video/frames must be uint8 [frames, rows, cols], got "
                           f"{getattr(ds, 'shape', '?')} {getattr(ds, 'dtype', '?')}")
    if int(np.prod(ds.shape)) > MAX_VIDEO_BYTES:
        raise RunFileError(f"{path}: /video/frames holds {np.prod(ds.shape) / 2**30:.1f} GiB of frames, "
                           f"more than the {MAX_VIDEO_BYTES >> 30} GiB frontrheo reads: render to a video file")


def lumped_run(t_s: Sequence[float], height_m: float, width_m: float, pressure_Pa: float,
               tube: Sequence[Tube], fluid: dict[str, Any], method: str = "closed-form",
               x0_m: float = 0.0, t0_s: float = 0.0) -> RunFile:
    """The lumped model's trace as a :class:`RunFile` (generator "lumped").

    x(t) is :func:`frontrheo.theory.front_position` (``method="closed-form"``) or
    :func:`frontrheo.theory.integrate_front` (``"ode"``) for the drive ΔP + p_c of the
    setup, from x0_m at t0_s (docs/physics.md "Front dynamics", "Power-law fluid").
    """
    from . import __version__
    from .theory import front_position, integrate_front

    solvers = {"closed-form": front_position, "ode": integrate_front}
    if method not in solvers:
        raise SetupError(f"lumped method must be one of {', '.join(solvers)}, got {method!r}")
    t = np.asarray(t_s, float)
    draft = RunFile(t, np.zeros_like(t), height_m, width_m, pressure_Pa, tuple(tube), dict(fluid),
                    "lumped", __version__, x0_m=x0_m, t0_s=t0_s, extra={"lumped_method": method})
    setup = draft.setup()
    K, n = draft.K_n
    x = solvers[method](t, setup.drive, K, n, setup.channel, setup.tubes, x0_m, t0_s)
    return replace(draft, x_m=np.asarray(x, float))


def _check_trace(t: np.ndarray, x: np.ndarray, err) -> None:
    if t.ndim != 1 or x.shape != t.shape:
        raise RunFileError(f"/trace/t_s and /trace/x_m must be 1-D of equal length, got {t.shape} and {x.shape}")
    if err is not None and np.shape(err) != t.shape:
        raise RunFileError(f"/trace/x_err_m has shape {np.shape(err)}, not {t.shape}")
    if len(t) < 2:
        raise RunFileError(f"the trace has {len(t)} samples: too few")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise RunFileError("the trace holds non-finite values")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0])
        raise RunFileError(f"/trace/t_s is not increasing: t[{k + 1}] = {t[k + 1]:.6g} s after t[{k}] = {t[k]:.6g} s")


def check_filling(x: np.ndarray) -> None:
    """A filling's front advances from the inlet: x ≥ 0, a net rise, and backward steps
    (noise, a jittery front) adding up to less than half of that rise."""
    rise = float(x[-1] - x[0])
    span = float(np.ptp(x))
    if span == 0.0:
        raise RunFileError("/trace/x_m is constant: the front never moves")
    if x.min() < -max(1e-6, 0.01 * span):
        raise RunFileError(f"/trace/x_m reaches {x.min() * 1e3:.4g} mm: positions are measured from the "
                           "channel inlet and cannot be negative")
    if rise <= 0:
        raise RunFileError(f"/trace/x_m falls by {-rise * 1e3:.4g} mm: a receding front is not a filling")
    back = float(-np.diff(x)[np.diff(x) < 0].sum())
    if back > 0.5 * rise:
        raise RunFileError(f"/trace/x_m goes back by {back * 1e3:.4g} mm in all against a net rise of "
                           f"{rise * 1e3:.4g} mm: noise, not a filling front")


def _check_fluid(fluid: dict) -> None:
    if not isinstance(fluid, dict):
        raise RunFileError("attribute fluid must be a JSON object")
    model = fluid.get("model")
    if model not in FLUID_MODELS:
        raise RunFileError(f"fluid model must be one of {', '.join(FLUID_MODELS)}, got {model!r}")
    missing = [k for k in FLUID_MODELS[model] if fluid.get(k) is None]
    if missing:
        raise RunFileError(f"{model} fluid needs {', '.join(missing)}")
    if (fluid.get("surface_tension_N_m") is None) != (fluid.get("contact_angle_deg") is None):
        raise RunFileError("fluid needs both surface_tension_N_m and contact_angle_deg, or neither")
    limits = {"viscosity_Pa_s": (0.0, 1e6), "K_Pa_sn": (0.0, 1e6), "n": (0.05, 3.0),
              "density_kg_m3": (0.0, 1e5), "surface_tension_N_m": (0.0, 1.0), "contact_angle_deg": (-1e-9, 180.0)}
    for key, (lo, hi) in limits.items():
        value = fluid.get(key)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo < value <= hi:
            raise RunFileError(f"fluid {key} = {value!r} is not a physical value ({lo:g} < value ≤ {hi:g})")


def _rendering(attrs: dict, holds_frames: bool, path: Path) -> Rendering | None:
    video = attrs.get("video_path")
    if video is None and not holds_frames:
        return None
    if "video_fps" not in attrs:
        raise RunFileError("a rendered video needs the attribute video_fps")
    video_path = None
    if video is not None:
        video_path = Path(video) if Path(video).is_absolute() else path.parent / video
    px = attrs.get("video_px_per_m")
    return Rendering(float(attrs["video_fps"]), video_path, float(attrs.get("video_t0_s", 0.0)),
                     float(attrs.get("video_inlet_offset_m", 0.0)), None if px is None else float(px))


def _json(attrs: dict, key: str, path: Path):
    try:
        return json.loads(attrs[key])
    except (TypeError, json.JSONDecodeError):
        raise RunFileError(f"attribute {key} is not valid JSON: {attrs[key]!r}") from None


def _plain(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v
