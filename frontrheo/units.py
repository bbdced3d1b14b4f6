"""Quantities with units, parsed once at the edge.

Everything inside frontrheo is a bare SI float. Text such as ``"300um"``, ``"5cm"``,
``"400Pa"``, ``"72mN/m"``, ``"30deg"``, ``"120px/mm"`` or ``"500fps"`` is turned into SI
here, and a missing or wrong dimension is a :class:`~frontrheo.errors.UnitError`.

The text has a strict form: one decimal number (``150``, ``0.5``, ``1.2e-3``), then a
unit made of names joined by ``*``, ``/`` or ``·`` with small integer powers
(``mN/m``, ``Pa*s``, ``m^2``), optionally followed by a tolerance, ``±2um``, ``+-2um`` or
``±1%`` (one standard uncertainty; ``%`` is relative to the value). Pint reads the unit
only, never arithmetic, and the text is at most :data:`MAX_LENGTH` characters, so a
quantity cannot make the parser run away. A decimal comma (``500,0``) is refused rather
than read as a digit group.

One pint registry serves the package. Two pint defaults are redefined because they clash
with the microscopy meaning: ``px`` is an image pixel (its own dimension, not a CSS
length) and ``fps`` is frames per second (not feet per second).
"""
from __future__ import annotations

import math
import re
from typing import NamedTuple

import pint

from .errors import UnitError

ureg = pint.UnitRegistry(on_redefinition="ignore", cache_folder=":auto:")  # the parsed registry is cached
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
    "density": ("[mass] / [length] ** 3", "kg/m**3"),
    "rate": ("1 / [time]", "1/s"),
    "velocity": ("[length] / [time]", "m/s"),
    "temperature": ("[temperature]", "K"),
    "temperature_coefficient": ("1 / [temperature]", "1/K"),
}

MAX_LENGTH = 64

_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d{1,3})?"
_NAME = r"[A-Za-zµμΩ°]+(?:\^?-?[1-4])?"
_UNIT = rf"{_NAME}(?:\s*[*/·]\s*{_NAME})*"
_QUANTITY = re.compile(rf"\s*(?P<number>{_NUMBER})\s*(?P<unit>/?\s*{_UNIT})?\s*")
_TOLERANCE = re.compile(rf"\s*(?P<number>{_NUMBER})\s*(?P<unit>{_UNIT}|%)?\s*")
_DECIMAL_COMMA = re.compile(r"^\s*[+-]?\d*,\d")


class Measurement(NamedTuple):
    """A value and its standard uncertainty (None when no tolerance was given), SI."""

    value: float
    u: float | None


def parse_quantity(text: str | float | int, kind: str) -> float:
    """Parse ``text`` as a quantity of ``kind`` and return its SI magnitude.

    Parameters
    ----------
    text : str or number
        e.g. ``"300um"``. A bare number is accepted only for ``frame_rate`` (frames per
        second); every other kind needs its unit, so ``"300"`` for a height is an error.
        A tolerance is refused here (see :func:`parse_measurement`).
    kind : str
        One of :data:`KINDS` (``length``, ``pressure``, ``surface_tension``, ``viscosity``,
        ``time``, ``angle``, ``scale``, ``frame_rate``, ``density``, ``temperature``,
        ``temperature_coefficient``).

    Returns
    -------
    float
        Magnitude in SI (m, Pa, N/m, Pa·s, s, rad, px/m, frames/s, kg/m³, K, 1/K).
    """
    m = parse_measurement(text, kind)
    if m.u is not None:
        raise UnitError(f"{kind} {str(text).strip()!r}: a tolerance is not accepted here")
    return m.value


def parse_measurement(text: str | float | int, kind: str) -> Measurement:
    """Parse ``text`` (a quantity of ``kind``, optionally ``±`` a tolerance) into SI.

    The tolerance is one standard uncertainty (k = 1, as in the GUM), in a unit of the
    same kind or in % of the value; it is returned as an absolute SI value.

    A temperature is written in ``C`` (``°C``, ``degC``) or ``K``; its tolerance is a
    temperature difference (``±0.5K`` and ``±0.5C`` are the same), never a percentage. A
    temperature coefficient is written per kelvin, ``-2.4%/K`` or ``-0.024K^-1``.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        if kind != "frame_rate":
            raise UnitError(f"{kind} {text!r} has no unit (e.g. {_example(kind)})")
        return Measurement(_finite(float(text), kind, text), None)
    if not isinstance(text, str):
        raise UnitError(f"{kind} {text!r} must be text with a unit (e.g. {_example(kind)})")
    raw = text.strip()
    if not raw:
        raise UnitError(f"empty {kind}")
    if len(raw) > MAX_LENGTH:
        raise UnitError(f"{kind} {raw[:20]!r}…: longer than {MAX_LENGTH} characters")
    body = raw.replace("%/", "percent/") if kind == "temperature_coefficient" else raw  # "%/K": a unit
    main, sep, tol = body.replace("+-", "±").partition("±")
    value = _parse_one(main, kind, raw)
    if not sep:
        return Measurement(value, None)
    m = _TOLERANCE.fullmatch(tol)
    if m is None:
        raise UnitError(f"cannot parse the tolerance in {kind} {raw!r} (e.g. ±2um or ±1%)")
    if m["unit"] == "%":
        if kind == "temperature":
            raise UnitError(f"temperature {raw!r}: give its tolerance in K (e.g. ±0.5K), not in %")
        if value == 0 and float(m["number"]) != 0:
            raise UnitError(f"{kind} {raw!r}: a tolerance in % of a zero value is zero; give it in a unit "
                            f"(e.g. {main.strip()}±{_example(kind).strip(chr(39))})")
        u = abs(value) * float(m["number"]) / 100.0
    else:
        u = _parse_one(tol, kind, raw, difference=True)
    if not (math.isfinite(u) and u >= 0):
        raise UnitError(f"the tolerance in {kind} {raw!r} must be a non-negative number")
    return Measurement(value, abs(u))


#: how a temperature's unit may be written -> pint's name (a lone "C" is Celsius, not coulomb);
#: a temperature difference (a tolerance) is read in the "delta" units
_CELSIUS = {"C": "degC", "°C": "degC", "degC": "degC", "celsius": "degC", "K": "kelvin", "kelvin": "kelvin"}


def _parse_one(text: str, kind: str, raw: str, difference: bool = False) -> float:
    if _DECIMAL_COMMA.match(text):
        raise UnitError(f"{kind} {raw!r}: write decimals with a point ({text.replace(',', '.').strip()}); "
                        "a comma is read neither as a decimal mark nor as a digit group")
    m = _QUANTITY.fullmatch(text)
    if m is None:
        wanted = "a number, with a unit or not" if kind == "frame_rate" else "a number and a unit"
        raise UnitError(f"cannot parse {kind} {raw!r}: expected {wanted} (e.g. {_example(kind)})")
    number = float(m["number"])
    unit_text = (m["unit"] or "").replace("µ", "u").replace("μ", "u").replace("·", "*").replace("^", "**")
    if unit_text.startswith("/"):  # "25/s": a rate
        unit_text = "1" + unit_text
    if not unit_text:
        if kind == "frame_rate":
            return _finite(number, kind, raw)
        raise UnitError(f"{kind} {raw!r} has no unit (e.g. {_example(kind)})")
    if kind == "temperature":
        name = _CELSIUS.get(unit_text.strip())
        if name is None:
            raise UnitError(f"temperature {raw!r} must be in C (°C, degC) or K, e.g. 22C or 295K")
        unit_text = "delta_degC" if difference and name == "degC" else name
    try:
        unit = ureg.parse_units(unit_text)
    except Exception:  # pint raises several types for an unknown unit
        raise UnitError(f"{kind} {raw!r}: unknown unit {m['unit']!r} (e.g. {_example(kind)})") from None
    q = ureg.Quantity(number, unit)
    dim, si = KINDS[kind]
    if kind == "frame_rate" and q.check("1 / [time]"):
        q = q * ureg.frame
    if kind == "angle":
        if not q.dimensionless or unit_text.strip() in ("percent", "%"):
            raise UnitError(f"angle {raw!r} must be in deg or rad")
        return _finite(float(q.to("radian").magnitude), kind, raw)
    if not q.check(dim):
        raise UnitError(f"{kind} {raw!r} has dimension {q.dimensionality}, expected {dim} (e.g. {_example(kind)})")
    return _finite(float(q.to(si).magnitude), kind, raw)


def _finite(value: float, kind: str, raw) -> float:
    if not math.isfinite(value):
        raise UnitError(f"{kind} {raw!r} is not finite")
    return value


def _example(kind: str) -> str:
    return {
        "length": "'300um'", "pressure": "'400Pa'", "surface_tension": "'72mN/m'",
        "viscosity": "'1mPa*s'", "time": "'2ms'", "angle": "'30deg'",
        "scale": "'120px/mm'", "frame_rate": "500 or '500fps'", "density": "'1000kg/m^3'", "rate": "'25/s'",
        "velocity": "'2mm/s'", "temperature": "'22C'", "temperature_coefficient": "'-2.4%/K'",
    }[kind]
