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
    inlet_offset = "2mm"
    direction = "left-to-right"   # or "right-to-left", "auto"
    segment = "1mm"
    fluid = "newtonian"           # or "power-law", "auto"

Command-line flags win over the sidecar. Units are parsed here, once; :class:`Setup`
holds SI floats.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .errors import SetupError
from .theory import Channel, Tube, capillary_pressure
from .units import parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

FLUIDS = ("auto", "newtonian", "power-law")
DIRECTIONS = ("auto", "left-to-right", "right-to-left")

#: setup key -> quantity kind (None: not a quantity)
KEYS: dict[str, str | None] = {
    "height": "length", "width": "length", "pressure": "pressure", "tube": None,
    "surface_tension": "surface_tension", "contact_angle": "angle", "fps": "frame_rate",
    "scale": "scale", "inlet_offset": "length", "direction": None, "segment": "length",
    "fluid": None,
}


@dataclass(frozen=True)
class Setup:
    """Geometry, drive and camera of one recording, SI (m, Pa, N/m, rad, frames/s, px/m)."""

    height: float
    width: float = 1e-3
    pressure: float | None = None
    tubes: tuple[Tube, ...] = ()
    surface_tension: float | None = None
    contact_angle: float | None = None
    fps: float | None = None
    scale: float | None = None
    inlet_offset: float = 0.0
    direction: str = "auto"
    segment: float = 1e-3
    fluid: str = "auto"

    def __post_init__(self):
        Channel(self.height, self.width)  # validates the geometry
        for name in ("fps", "scale"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise SetupError(f"{name} must be positive, got {value!r}")
        if not self.segment > 0:
            raise SetupError(f"segment must be positive, got {self.segment!r} m")
        if self.inlet_offset < 0:
            raise SetupError(f"inlet offset must be ≥ 0, got {self.inlet_offset!r} m")
        if self.fluid not in FLUIDS:
            raise SetupError(f"fluid must be one of {', '.join(FLUIDS)}, got {self.fluid!r}")
        if self.direction not in DIRECTIONS:
            raise SetupError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")
        if (self.surface_tension is None) != (self.contact_angle is None):
            raise SetupError("capillary pressure needs both surface tension and contact angle")
        if self.drive is not None and not self.drive > 0:
            raise SetupError(f"driving pressure ΔP + p_c = {self.drive:.4g} Pa is not positive: "
                             "the meniscus would hold the liquid back")

    @property
    def channel(self) -> Channel:
        return Channel(self.height, self.width)

    @property
    def capillary_pressure(self) -> float:
        """Signed p_c [Pa] (0 when surface tension and contact angle are not given)."""
        if self.surface_tension is None:
            return 0.0
        return float(capillary_pressure(self.surface_tension, self.contact_angle, self.channel))

    @property
    def drive(self) -> float | None:
        """Total driving pressure ΔP + p_c [Pa], or None without an inlet pressure."""
        return None if self.pressure is None else self.pressure + self.capillary_pressure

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
            "inlet_offset_mm": self.inlet_offset * 1e3,
            "direction": self.direction, "segment_mm": self.segment * 1e3, "fluid": self.fluid,
        }


def parse_tube(text: str) -> Tube:
    """``"5cm:125um"`` → Tube(length=0.05, radius=125e-6)."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise SetupError(f"tube {text!r} must be LENGTH:RADIUS, e.g. 5cm:125um")
    return Tube(parse_quantity(parts[0], "length"), parse_quantity(parts[1], "length"))


def build_setup(values: Mapping[str, Any]) -> Setup:
    """Turn raw key → text values (flags, sidecar) into a :class:`Setup`.

    Keys may use ``-`` or ``_``; ``None`` values are ignored; an unknown key is an error.
    """
    kwargs: dict[str, Any] = {}
    for raw_key, value in values.items():
        if value is None:
            continue
        key = raw_key.replace("-", "_")
        if key not in KEYS:
            raise SetupError(f"unknown setup key {raw_key!r} (known: {', '.join(KEYS)})")
        kind = KEYS[key]
        if key == "tube":
            tubes = [value] if isinstance(value, str) else list(value)
            kwargs["tubes"] = tuple(parse_tube(t) for t in tubes)
        elif kind is None:
            kwargs[key] = str(value)
        else:
            kwargs[key] = parse_quantity(value, kind)
    if "height" not in kwargs:
        raise SetupError("the channel height is required (--height, e.g. 300um)")
    return Setup(**kwargs)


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
    except tomllib.TOMLDecodeError as exc:
        raise SetupError(f"{path}: not valid TOML ({exc})") from None


def resolve_setup(recording: str | Path, flags: Mapping[str, Any]) -> Setup:
    """Setup of ``recording``: its sidecar's values overridden by ``flags``."""
    merged = {k.replace("-", "_"): v for k, v in read_sidecar(recording).items()}
    merged.update({k.replace("-", "_"): v for k, v in flags.items() if v is not None and v != []})
    return build_setup(merged)
