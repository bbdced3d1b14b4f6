"""Units at the edge, the setup, and sidecar files."""
import math

import pytest

from frontrheo.config import build_setup, resolve_setup, sidecar_path
from frontrheo.errors import SetupError, UnitError
from frontrheo.units import parse_quantity


@pytest.mark.parametrize("text, kind, value", [
    ("300um", "length", 300e-6), ("300 µm", "length", 300e-6), ("5cm", "length", 0.05), ("1mm", "length", 1e-3),
    ("400Pa", "pressure", 400.0), ("72mN/m", "surface_tension", 0.072), ("30deg", "angle", math.radians(30)),
    ("120px/mm", "scale", 120e3), ("500fps", "frame_rate", 500.0), ("500", "frame_rate", 500.0),
    (500, "frame_rate", 500.0), ("1mPa*s", "viscosity", 1e-3)])
def test_parse_quantity(text, kind, value):
    assert parse_quantity(text, kind) == pytest.approx(value)


@pytest.mark.parametrize("text, kind, message", [
    ("300", "length", "no unit"), ("300Pa", "length", "dimension"), ("three", "length", "cannot parse"),
    ("30", "angle", "no unit"), ("2kg", "angle", "deg or rad"), (300, "pressure", "no unit"),
    ("5 ft/s", "frame_rate", "dimension"), ("", "length", "empty")])
def test_bad_units_are_clear_errors(text, kind, message):
    with pytest.raises(UnitError, match=message):
        parse_quantity(text, kind)


def test_build_setup_and_capillary_pressure():
    s = build_setup({"height": "150um", "pressure": "500Pa", "tube": ["5cm:125um", "1cm:250um"],
                     "surface-tension": "72mN/m", "contact_angle": "30deg"})
    assert s.width == 1e-3 and len(s.tubes) == 2 and s.tubes[0].radius == pytest.approx(125e-6)
    assert s.drive == pytest.approx(500 + 956, abs=1)


@pytest.mark.parametrize("values, message", [
    ({}, "height is required"), ({"height": "-150um"}, "positive"), ({"height": "150um", "tube": "5cm"}, "LENGTH:RADIUS"),
    ({"height": "150um", "tube": "5cm:-1um"}, "radius"), ({"height": "150um", "colour": "red"}, "unknown setup key"),
    ({"height": "150um", "surface_tension": "72mN/m"}, "both"), ({"height": "150um", "segment": "0mm"}, "segment"),
    ({"height": "150um", "pressure": "100Pa", "surface_tension": "72mN/m", "contact_angle": "150deg"}, "hold the liquid back"),
    ({"height": "150um", "fluid": "honey"}, "fluid")])
def test_bad_setups(values, message):
    with pytest.raises(SetupError, match=message):
        build_setup(values)


def test_sidecar_is_read_and_flags_win(tmp_path):
    video = tmp_path / "rec.avi"
    video.write_bytes(b"")
    sidecar_path(video).write_text('height = "300um"\npressure = "400Pa"\nfps = 250\n')
    s = resolve_setup(video, {"pressure": "500Pa", "height": None, "tube": []})
    assert s.height == pytest.approx(300e-6) and s.pressure == 500.0 and s.fps == 250.0


def test_broken_sidecar(tmp_path):
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_text("height = = 3")
    with pytest.raises(SetupError, match="TOML"):
        resolve_setup(video, {})
