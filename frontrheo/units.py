"""Quantities with units, parsed once at the edge.

Everything inside frontrheo is a bare SI float. Text such as ``"300um"``, ``"5cm"``,
``"400Pa"``, ``"72mN/m"``, ``"30deg"``, ``"120px/mm"`` or ``"500fps"`` is turned into SI
here, and a missing or wrong dimension is a :class:`~frontrheo.errors.UnitError`.

One pint registry serves the package. Two pint defaults are redefined because they clash
with the microscopy meaning: ``px`` is an image pixel (its own dimension, not a CSS
length) and ``fps`` is frames per second (not feet per second).
"""
from __future__ import annotations

import math

import pint

from .errors import UnitError

ureg = pint.UnitRegistry(on_redefinition="ignore")
ureg.define("pixel = [image_pixel] = px")
ureg.define("frame = [frame_count]")
ureg.define("fps = frame / second")

#: kind name -> (pint dimensionality, SI unit the magnitude is returned in)
KINDS: dict[str, tuple[str, str]] = {
    "length": ("[length]", "m"),
    "pressure": ("[pressure]", "Pa"),
    "surface_tension": ("[force] / [length]", "N/m"),
    "viscosity": ("[pressure] * [time]", "Pa*s"),
    "time": ("[time]", "s"),
    "angle": ("", "rad"),
    "scale": ("[image_pixel] / [length]", "px/m"),
    "frame_rate": ("[frame_count] / [time]", "fps"),
}


def parse_quantity(text: str | float | int, kind: str) -> float:
    """Parse ``text`` as a quantity of ``kind`` and return its SI magnitude.

    Parameters
    ----------
    text : str or number
        e.g. ``"300um"``. A bare number is accepted only for ``frame_rate`` (frames per
        second); every other kind needs its unit, so ``"300"`` for a height is an error.
    kind : str
        One of :data:`KINDS` (``length``, ``pressure``, ``surface_tension``, ``viscosity``,
        ``time``, ``angle``, ``scale``, ``frame_rate``).

    Returns
    -------
    float
        Magnitude in SI (m, Pa, N/m, Pa·s, s, rad, px/m, frames/s).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    dim, si = KINDS[kind]
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        if kind == "frame_rate":
            return float(text)
        raise UnitError(f"{kind} {text!r} has no unit (e.g. {_example(kind)})")
    raw = str(text).strip()
    if not raw:
        raise UnitError(f"empty {kind}")
    try:
        q = ureg.Quantity(raw.replace("µ", "u").replace("μ", "u"))
    except Exception:  # pint raises many types for unparsable text
        raise UnitError(f"cannot parse {kind} {raw!r} (e.g. {_example(kind)})") from None
    if q.unitless:
        if kind == "frame_rate":
            return float(q.magnitude)
        raise UnitError(f"{kind} {raw!r} has no unit (e.g. {_example(kind)})")
    if kind == "frame_rate" and q.check("1 / [time]"):
        q = q * ureg.frame
    if kind == "angle":
        if not q.dimensionless:
            raise UnitError(f"angle {raw!r} must be in deg or rad")
        value = q.to("radian").magnitude
    else:
        if not q.check(dim):
            raise UnitError(f"{kind} {raw!r} has dimension {q.dimensionality}, expected {dim} (e.g. {_example(kind)})")
        value = q.to(si).magnitude
    value = float(value)
    if not math.isfinite(value):
        raise UnitError(f"{kind} {raw!r} is not finite")
    return value


def _example(kind: str) -> str:
    return {
        "length": "'300um'", "pressure": "'400Pa'", "surface_tension": "'72mN/m'",
        "viscosity": "'1mPa*s'", "time": "'2ms'", "angle": "'30deg'",
        "scale": "'120px/mm'", "frame_rate": "'500fps'",
    }[kind]
