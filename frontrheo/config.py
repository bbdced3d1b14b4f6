"""The experimental setup of one recording, from flags and a sidecar TOML file.

A recording may carry its own setup in ``<stem>.toml`` beside it (for a folder of
images, ``<folder>.toml`` beside the folder) with the same keys as the command line::

    height = "300um"
    width = "1mm"
    pressure = "500Pa"
    tube = ["5cm:125um"]          # one LENGTH:RADIUS per tube segment
    surface_tension = "72mN/m"
    contact_angle = "30deg"
    fps = 500
    scale = "120px/mm"
    inlet_offset = "2mm"          # negative: the inlet lies inside the frame
    inlet_at = 212                # or: the pixel (along the flow) where the channel begins
    direction = "left-to-right"   # or "right-to-left", "up", "down", "auto"
    roi = "0,120,800,300"         # X,Y,W,H in px: the part of the frame to analyse
    liquid = "darker"             # or "brighter": how the liquid looks against the dry channel
    segment = "1mm"
    fluid = "newtonian"           # or "power-law", "auto"
    temperature = "22C±0.5K"      # of the liquid: the viscosity reported is at this temperature
    viscosity_tc = "-2.4%/K"      # the fluid's d ln η/dT (default: water's at the temperature)
    density = "998kg/m^3"         # default: water's at the temperature (inertia and entrance)
    front_model = "auto"          # or "quasi-steady": inertia and entrance left out (docs/physics.md)

Geometry, drive, scale, inlet offset, temperature and density may carry a tolerance, one
standard uncertainty: ``height = "150um±2um"``, ``pressure = "500Pa±1%"``; the value's 95 %
interval, value ± 2u, must itself lie within the quantity's range (:func:`check_tolerance`).
Command-line flags win over the sidecar. Units are parsed here, once; :class:`Setup` holds SI floats, and every value is
checked against a physical range (:data:`RANGES`).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from . import water
from .errors import SetupError, UnitError
from .theory import Channel, Tube, capillary_pressure
from .uncertainty_table import COVERAGE_FACTOR
from .units import parse_measurement, parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

FLUIDS = ("auto", "newtonian", "power-law")
#: flow directions in the frame: the liquid moves towards the right, left, top or bottom
DIRECTIONS = ("auto", "left-to-right", "right-to-left", "up", "down")
LIQUIDS = ("darker", "brighter")
#: the front model: inertia and entrance modelled where they matter, or never
FRONT_MODELS = ("auto", "quasi-steady")

#: setup key -> quantity kind (None: not a quantity)
KEYS: dict[str, str | None] = {
    "height": "length", "width": "length", "pressure": "pressure", "tube": None,
    "surface_tension": "surface_tension", "contact_angle": "angle", "fps": "frame_rate",
    "scale": "scale", "inlet_offset": "length", "inlet_at": None, "direction": None, "roi": None,
    "liquid": None, "segment": "length", "fluid": None, "front_model": None,
    "temperature": "temperature", "viscosity_tc": "temperature_coefficient", "density": "density",
    "side_walls": None,
}
#: keys whose value may carry a tolerance (±)
WITH_TOLERANCE = {"height", "width", "pressure", "surface_tension", "contact_angle", "fps", "scale",
                  "inlet_offset", "temperature", "viscosity_tc", "density"}

#: physical range of each quantity (SI, inclusive), with the unit and factor of the message
RANGES: dict[str, tuple[float, float, str, float]] = {
    "height": (1e-6, 0.01, "um", 1e6), "width": (1e-6, 100.0, "mm", 1e3),  # up to a slit (sph-2d videos)
    "pressure": (0.0, 1e6, "Pa", 1.0), "surface_tension": (1e-4, 1.0, "mN/m", 1e3),
    "contact_angle": (0.0, math.pi, "deg", 180 / math.pi), "fps": (1e-3, 1e7, "fps", 1.0),
    "scale": (1e3, 1e8, "px/mm", 1e-3), "inlet_offset": (-1.0, 1.0, "mm", 1e3),
    "segment": (1e-6, 1.0, "mm", 1e3), "tube_length": (1e-9, 100.0, "mm", 1e3),
    "tube_radius": (1e-6, 0.01, "um", 1e6),
    "temperature": (233.15, 473.15, "K", 1.0), "viscosity_tc": (-0.5, 0.5, "%/K", 100.0),
    "density": (1.0, 2.5e4, "kg/m³", 1.0),
}


def check_range(name: str, value: float) -> None:
    """Refuse ``value`` of quantity ``name`` outside its physical range (:data:`RANGES`)."""
    lo, hi, unit, k = RANGES[name]
    if not (math.isfinite(value) and lo <= value <= hi):
        label = name.replace("_", " ")
        raise SetupError(f"{label} {value * k:.6g} {unit} is outside the range frontrheo accepts "
                         f"({lo * k:g}–{hi * k:g} {unit})")


def check_tolerance(name: str, text: str, value: float, u: float, bounds: tuple[float, float] | None = None,
                    why: str = "the range frontrheo accepts") -> None:
    """Refuse a tolerance ``u`` of quantity ``name`` (as ``text`` gives it) whose 95 % interval,
    value ± 2u, leaves ``bounds`` (SI; default its physical range, :data:`RANGES`): the
    uncertainty budget evaluates the model at value ± u and its Monte Carlo check draws
    beyond, so the interval must hold values the model accepts (a positive height, an angle
    within 0–180°)."""
    lo, hi, unit, k = RANGES[name]
    lo, hi = bounds if bounds is not None else (lo, hi)
    a, b = value - COVERAGE_FACTOR * u, value + COVERAGE_FACTOR * u
    if not (lo <= a and b <= hi):
        raise SetupError(f"{text.strip()}: the tolerance is too large: value ± 2u (the 95 % interval) = "
                         f"{a * k:.4g} to {b * k:.4g} {unit} leaves {why} ({lo * k:g}–{hi * k:g} {unit}), "
                         "where the uncertainty budget evaluates the model")


@dataclass(frozen=True)
class Setup:
    """Geometry, drive and camera of one recording, SI (m, Pa, N/m, rad, frames/s, px/m, K,
    1/K, kg/m³).

    Without ``pressure`` (or with ΔP = 0) but with surface tension and contact angle the
    filling is capillary (the drive is p_c alone, :attr:`capillary_filling`). ``temperature``
    is the liquid's, ``viscosity_tc`` its d ln η/dT (None: water's), ``density`` its density (None: water's at the
    temperature). ``front_model`` "auto" fits the front with the liquid's inertia and the
    entrance losses where they take more than 0.1 % of the drive, "quasi-steady" never.
    ``side_walls`` False: the recording is of a 2-D slice of the channel (an sph2d run), a
    channel without side walls (:class:`frontrheo.theory.Channel`)."""

    height: float
    width: float = 1e-3
    pressure: float | None = None
    tubes: tuple[Tube, ...] = ()
    surface_tension: float | None = None
    contact_angle: float | None = None
    fps: float | None = None
    scale: float | None = None
    inlet_offset: float | None = None  # None: not given (see edge_offset)
    inlet_at: float | None = None
    direction: str = "auto"
    roi: tuple[int, int, int, int] | None = None
    liquid: str = "darker"
    segment: float = 1e-3
    fluid: str = "auto"
    tolerances: Mapping[str, float] = field(default_factory=dict)
    temperature: float | None = None
    viscosity_tc: float | None = None
    density: float | None = None
    front_model: str = "auto"
    side_walls: bool = True

    def __post_init__(self):
        Channel(self.height, self.width)  # validates the geometry
        if not isinstance(self.side_walls, bool):
            raise SetupError(f"side_walls must be true or false, got {self.side_walls!r}")
        for name in ("fps", "scale", "segment"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise SetupError(f"{name} must be positive, got {value!r}")
        if self.inlet_at is not None and self.inlet_offset not in (None, 0.0):
            raise SetupError("give the inlet either as inlet_at (px) or as inlet_offset (length), not both")
        if self.inlet_at is not None and not (math.isfinite(self.inlet_at) and 0 <= self.inlet_at <= 1e5):
            raise SetupError(f"inlet_at must be a pixel position in the frame, got {self.inlet_at!r}")
        if self.roi is not None and (len(self.roi) != 4 or min(self.roi[:2]) < 0 or min(self.roi[2:]) < 16):
            raise SetupError(f"roi {self.roi!r} must be X,Y,W,H in px with X, Y ≥ 0 and W, H ≥ 16")
        if self.liquid not in LIQUIDS:
            raise SetupError(f"liquid must be one of {', '.join(LIQUIDS)}, got {self.liquid!r}")
        unknown = set(self.tolerances) - WITH_TOLERANCE - {f"tube{i}_{p}" for i in range(len(self.tubes))
                                                           for p in ("length", "radius")}
        if unknown:
            raise SetupError(f"no tolerance may be given for {', '.join(sorted(unknown))}")
        if self.fluid not in FLUIDS:
            raise SetupError(f"fluid must be one of {', '.join(FLUIDS)}, got {self.fluid!r}")
        if self.front_model not in FRONT_MODELS:
            raise SetupError(f"front_model must be one of {', '.join(FRONT_MODELS)}, got {self.front_model!r}")
        if self.direction not in DIRECTIONS:
            raise SetupError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")
        if "viscosity_tc" in self.tolerances and self.temperature is None:
            raise SetupError("viscosity_tc: its tolerance enters the uncertainty budget through the temperature's; "
                             "give the temperature too (e.g. 22C±0.5K)")
        if (self.surface_tension is None) != (self.contact_angle is None):
            raise SetupError("capillary pressure needs both surface tension and contact angle")
        if self.drive is not None and not self.drive > 0:
            raise SetupError(f"driving pressure ΔP + p_c = {self.drive:.4g} Pa is not positive: "
                             "the meniscus would hold the liquid back")

    def checked(self) -> "Setup":
        """This setup, once every quantity is within its physical range (:data:`RANGES`):
        the check for values a user gave (flags, sidecars, manifests, run files)."""
        for name in ("height", "width", "pressure", "surface_tension", "contact_angle", "fps", "scale",
                     "inlet_offset", "segment", "temperature", "viscosity_tc", "density"):
            value = getattr(self, name)
            if value is not None:
                check_range(name, value)
        for tube in self.tubes:
            check_range("tube_length", tube.length)
            check_range("tube_radius", tube.radius)
        u_t = self.tolerances.get("temperature")
        if u_t is not None and self.viscosity_tc is None:
            check_tolerance("temperature", f"temperature {self.temperature - 273.15:g} °C ± {u_t:g} K",
                            self.temperature, u_t, water.VISCOSITY_RANGE,
                            "the range of water's η(T), used as no viscosity_tc is given")
        return self

    @property
    def edge_offset(self) -> float:
        """The inlet's distance beyond the frame's inlet-side edge [m], 0 where none is given."""
        return 0.0 if self.inlet_offset is None else self.inlet_offset

    @property
    def channel(self) -> Channel:
        return Channel(self.height, self.width, self.side_walls)

    @property
    def wall_distance(self) -> float:
        """How far apart [m] the walls a recording shows are: the width w, seen from above; a
        2-D slice's video (``side_walls`` False) shows the slice, its height b."""
        return self.width if self.side_walls else self.height

    @property
    def capillary_pressure(self) -> float:
        """Signed p_c [Pa] (0 when surface tension and contact angle are not given)."""
        if self.surface_tension is None:
            return 0.0
        return float(capillary_pressure(self.surface_tension, self.contact_angle, self.channel))

    @property
    def capillary_filling(self) -> bool:
        """Whether p_c alone drives the filling: surface tension and contact angle given, and
        no inlet pressure or ΔP = 0 (the same physics)."""
        return not self.pressure and self.surface_tension is not None

    @property
    def drive(self) -> float | None:
        """Total driving pressure ΔP + p_c [Pa]; p_c alone for capillary filling (no inlet
        pressure, surface tension and contact angle given); None with neither."""
        if self.pressure is None and self.surface_tension is None:
            return None
        return (self.pressure or 0.0) + self.capillary_pressure

    def describe(self) -> dict[str, Any]:
        """The inputs with their units, for summary files."""
        return {
            "height_um": self.height * 1e6, "width_mm": self.width * 1e3,
            "pressure_Pa": self.pressure,
            "tubes": [{"length_mm": t.length * 1e3, "radius_um": t.radius * 1e6} for t in self.tubes],
            "surface_tension_mN_m": None if self.surface_tension is None else self.surface_tension * 1e3,
            "contact_angle_deg": None if self.contact_angle is None else math.degrees(self.contact_angle),
            "capillary_pressure_Pa": self.capillary_pressure,
            "drive_Pa": self.drive,
            "fps_given": self.fps,
            "scale_given_px_mm": None if self.scale is None else self.scale * 1e-3,
            "inlet_offset_mm": self.edge_offset * 1e3, "inlet_offset_given": self.inlet_offset is not None,
            "inlet_at_px": self.inlet_at,
            "direction": self.direction, "roi_px": None if self.roi is None else list(self.roi),
            "liquid": self.liquid, "segment_mm": self.segment * 1e3, "fluid": self.fluid,
            "temperature_C": None if self.temperature is None else self.temperature - 273.15,
            "viscosity_tc_per_K": self.viscosity_tc,
            "density_kg_m3": self.density, "front_model": self.front_model, "side_walls": self.side_walls,
            "tolerances_SI": dict(sorted(self.tolerances.items())),
        }


def parse_tube(text: str) -> tuple[Tube, dict[str, float]]:
    """``"5cm:125um"`` → Tube(length=0.05, radius=125e-6), with the tolerances given
    (``"5cm±1mm:125um±2um"``) as {"length": u, "radius": u}."""
    parts = text.split(":") if isinstance(text, str) else []
    if len(parts) != 2:
        raise SetupError(f"tube {text!r} must be LENGTH:RADIUS, e.g. 5cm:125um")
    length, radius = parse_measurement(parts[0], "length"), parse_measurement(parts[1], "length")
    tol = {name: m.u for name, m in (("length", length), ("radius", radius)) if m.u is not None}
    return Tube(length.value, radius.value), tol


def parse_values(values: Mapping[str, Any], source: Path | None = None) -> dict[str, Any]:
    """Raw key → text values (flags, sidecar, manifest row) → :class:`Setup` arguments.

    Keys may use ``-`` or ``_``; ``None`` values are ignored; an unknown key or a value
    that does not parse, or a quantity outside its range (:data:`RANGES`), is an error naming
    the key and the value as given: as the file ``source`` spells it (``water.toml: side_walls:
    …``), or without one as a flag (``--segment: 0mm must be positive``).
    """
    kwargs: dict[str, Any] = {}
    tolerances: dict[str, float] = {}
    where = f"{source}: " if source is not None else ""
    for raw_key, value in values.items():
        if value is None:
            continue
        key = raw_key.replace("-", "_")
        if key not in KEYS:
            raise SetupError(f"{where}unknown setup key {raw_key!r} (known: {', '.join(KEYS)})")
        try:
            kwargs[key] = _parse_value(key, value, tolerances)
            if key in RANGES:
                _check_given(key, value, kwargs[key])
        except (SetupError, UnitError) as exc:
            name = raw_key if source is not None else f"--{raw_key.replace('_', '-')}"
            raise type(exc)(f"{where}{name}: {exc}") from None
    if "tube" in kwargs:
        kwargs["tubes"] = kwargs.pop("tube")
    if tolerances:
        kwargs["tolerances"] = tolerances
    return kwargs


def _check_given(key: str, text: Any, value: float) -> None:
    """Refuse a parsed quantity outside its range (:data:`RANGES`), naming the value as given."""
    lo, hi, unit, k = RANGES[key]
    if not math.isfinite(value) or lo <= value <= hi:
        return
    if lo > 0 >= value:
        raise SetupError(f"{text} must be positive")
    raise SetupError(f"{text} is outside the range frontrheo accepts ({lo * k:g}–{hi * k:g} {unit})")


def _parse_value(key: str, value: Any, tolerances: dict[str, float]) -> Any:
    kind = KEYS[key]
    if key == "tube":
        tubes = []
        if not isinstance(value, (str, list)):
            raise SetupError(f"{value!r} must be LENGTH:RADIUS text or a list of them, e.g. [\"5cm:125um\"]")
        for i, text in enumerate([value] if isinstance(value, str) else value):
            tube, tol = parse_tube(text)
            parts = dict(zip(("length", "radius"), text.split(":")))
            for name, u in tol.items():
                check_tolerance(f"tube_{name}", f"{name} {parts[name].strip()}", getattr(tube, name), u)
            tubes.append(tube)
            tolerances.update({f"tube{i}_{name}": u for name, u in tol.items()})
        return tuple(tubes)
    if key == "roi":
        return _parse_roi(value)
    if key == "inlet_at":
        return _parse_pixel(value)
    if key == "side_walls":  # a TOML boolean, or a manifest cell's text "true" / "false"
        flag = {"true": True, "false": False}.get(value.strip().lower()) if isinstance(value, str) else value
        if not isinstance(flag, bool):
            raise SetupError(f"{value!r} must be true or false")
        return flag
    if kind is None:
        if not isinstance(value, str):
            raise SetupError(f"{value!r} must be text")
        return value.strip()
    if key in WITH_TOLERANCE:
        m = parse_measurement(value, kind)
        if m.u is not None:
            check_tolerance(key, str(value), m.value, m.u)
            tolerances[key] = m.u
        return m.value
    return parse_quantity(value, kind)


def _parse_roi(value: Any) -> tuple[int, int, int, int]:
    parts = value.split(",") if isinstance(value, str) else list(value) if isinstance(value, list) else []
    try:
        roi = tuple(int(str(p).strip().removesuffix("px")) for p in parts)
    except ValueError:
        roi = ()
    if len(roi) != 4:
        raise SetupError(f"{value!r} must be X,Y,W,H in px, e.g. 0,120,800,300")
    return roi


def _parse_pixel(value: Any) -> float:
    text = str(value).strip().removesuffix("px") if not isinstance(value, bool) else ""
    try:
        px = float(text) if len(text) <= 16 else math.nan
    except ValueError:
        px = math.nan
    if not math.isfinite(px):
        raise SetupError(f"{value!r} must be a pixel position, e.g. 212 or 212px")
    return px


def build_setup(values: Mapping[str, Any]) -> Setup:
    """Turn raw key → text values (flags, sidecar) into a :class:`Setup`."""
    kwargs = parse_values(values)
    if "height" not in kwargs:
        raise SetupError("the channel height is required (--height, e.g. 300um)")
    return Setup(**kwargs).checked()


def sidecar_path(recording: str | Path) -> Path:
    """``run/video.avi`` → ``run/video.toml``; a folder ``run/frames`` → ``run/frames.toml``."""
    p = Path(recording)
    return p.with_name(p.name + ".toml") if p.is_dir() else p.with_suffix(".toml")


def read_sidecar(recording: str | Path) -> dict[str, Any]:
    """The sidecar's keys, or {} when there is none."""
    path = sidecar_path(recording)
    if not path.is_file():
        return {}
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except UnicodeDecodeError:
        raise SetupError(f"{path}: not a UTF-8 text file (a sidecar is TOML text)") from None
    except tomllib.TOMLDecodeError as exc:
        raise SetupError(f"{path}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise SetupError(f"{path}: cannot read the sidecar ({exc.strerror or exc})") from None


def setup_values(recording: str | Path, flags: Mapping[str, Any]) -> dict[str, Any]:
    """The raw setup values of ``recording``: its sidecar's overridden by ``flags``. A sidecar
    value that does not parse, and that no flag replaces, is an error naming the sidecar."""
    sidecar = {k.replace("-", "_"): v for k, v in read_sidecar(recording).items()}
    given = {k.replace("-", "_"): v for k, v in flags.items() if v is not None and v != []}
    parse_values({k: v for k, v in sidecar.items() if k not in given}, sidecar_path(recording))
    return {**sidecar, **given}


def resolve_setup(recording: str | Path, flags: Mapping[str, Any]) -> Setup:
    """Setup of ``recording``: its sidecar's values overridden by ``flags``."""
    return build_setup(setup_values(recording, flags))
