"""Units at the edge, the setup, and sidecar files."""
import math

import pytest

from frontrheo.config import Setup, build_setup, resolve_setup, sidecar_path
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
    ({"height": "150um", "fluid": "honey"}, "fluid"), ({"height": "150um", "front_model": "steady"}, "front_model")])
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


@pytest.mark.parametrize("text, kind", [
    ("10**10**10um", "length"), ("2*3um", "length"), ("1e3**2Pa", "pressure"), ("(1+1)mm", "length"),
    ("x" * 80, "length"), ("1e999um", "length"), ("um", "length"), ("5 um um", "length")])
def test_only_a_number_and_a_unit_are_read(text, kind):
    """pint reads the unit, never arithmetic; long or overflowing text is refused at once."""
    with pytest.raises(UnitError):
        parse_quantity(text, kind)


@pytest.mark.parametrize("text, kind", [("500,0", "frame_rate"), ("150,0um", "length"),
                                        ("72,8mN/m", "surface_tension"), ("1,000Pa", "pressure")])
def test_a_decimal_comma_is_refused_not_read_as_digit_grouping(text, kind):
    with pytest.raises(UnitError, match="decimals with a point"):
        parse_quantity(text, kind)


def test_tolerances_are_standard_uncertainties_in_si():
    from frontrheo.units import parse_measurement
    assert parse_measurement("150um±2um", "length") == pytest.approx((150e-6, 2e-6))
    assert parse_measurement("500Pa+-1%", "pressure") == pytest.approx((500.0, 5.0))
    assert parse_measurement("120px/mm±0.3%", "scale") == pytest.approx((120e3, 360.0))
    assert parse_measurement("150um", "length").u is None
    with pytest.raises(UnitError, match="tolerance"):
        parse_quantity("150um±2um", "length")  # where no tolerance is taken
    with pytest.raises(UnitError):
        parse_measurement("150um±", "length")
    s = build_setup({"height": "150um±2um", "tube": ["5cm±1mm:125um±2um"], "pressure": "500Pa±1%"})
    assert s.tolerances == pytest.approx({"height": 2e-6, "pressure": 5.0, "tube0_length": 1e-3,
                                          "tube0_radius": 2e-6})


@pytest.mark.parametrize("values, words", [
    ({"height": "150um", "contact_angle": "1000deg", "surface_tension": "72mN/m"}, "--contact-angle: 1000deg is outside"),
    ({"height": "150um", "fps": "1e20"}, "fps"), ({"height": "150um", "fps": "1e-300"}, "fps"),
    ({"height": "1e308um"}, "height"), ({"height": "150um", "pressure": "1e300Pa"}, "pressure"),
    ({"height": "150um", "scale": "1e-9px/mm"}, "scale"), ({"height": "150um", "segment": "1nm"}, "segment"),
    ({"height": "150um", "tube": "5km:125um"}, "tube length"), ({"height": "150um", "width": "5km"}, "width"),
    ({"height": "150um", "surface_tension": "5N/m", "contact_angle": "30deg"}, "--surface-tension: 5N/m is outside")])
def test_every_quantity_has_a_physical_range(values, words):
    with pytest.raises(SetupError, match=words):
        build_setup(values)


@pytest.mark.parametrize("content", [b"\xff\xfeh\x00e\x00i\x00", "height = '150um'\x00".encode(), b"\x89PNG\r\n"])
def test_binary_or_utf16_sidecars_are_clear_errors(tmp_path, content):
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_bytes(content)
    with pytest.raises(SetupError, match="rec.toml"):
        resolve_setup(video, {})


@pytest.mark.parametrize("toml, words", [("tube = 5", "tube"), ("height = [1, 2]", "height"),
                                         ("height = true", "height"), ("fps = 'fast'", "fps")])
def test_sidecar_values_of_the_wrong_type(tmp_path, toml, words):
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_text(toml + "\n")
    with pytest.raises((SetupError, UnitError), match=words):
        resolve_setup(video, {"height": None} if "height" in toml else {"height": "150um"})


@pytest.mark.parametrize("toml", ["side_walls = 'no'", "side_walls = 0", "side_walls = [false]", "side_walls = {a = 1}"])
def test_side_walls_other_than_true_or_false_is_refused(tmp_path, toml):
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_text("height = '300um'\n" + toml + "\n")
    with pytest.raises(SetupError, match=r"rec\.toml: side_walls: .* must be true or false"):
        resolve_setup(video, {})
    with pytest.raises(SetupError, match="side_walls must be true or false"):
        Setup(height=300e-6, side_walls=0)


@pytest.mark.parametrize("text, flag", [("false", False), ("FALSE", False), (" true ", True)])
def test_side_walls_as_a_manifest_cell_is_read(text, flag):
    """A manifest CSV's cells are text: ``side_walls`` false there must read as the boolean."""
    assert build_setup({"height": "300um", "side_walls": text}).side_walls is flag


def test_the_walls_a_recording_shows_are_the_width_apart_or_a_slices_height():
    assert Setup(height=300e-6, width=1e-3).wall_distance == 1e-3
    assert Setup(height=300e-6, width=1e-3, side_walls=False).wall_distance == 300e-6


def test_an_error_names_the_sidecar_it_comes_from_and_a_flag_replaces_a_bad_sidecar_value(tmp_path):
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_text("height = '300'\nwidth = '1mm'\n")
    with pytest.raises(UnitError, match=r"rec\.toml: height: length '300' has no unit"):
        resolve_setup(video, {})
    with pytest.raises(UnitError, match=r"^--width: "):  # a flag's error names the flag, not the file
        resolve_setup(video, {"height": "300um", "width": "1"})
    assert resolve_setup(video, {"height": "300um"}).height == pytest.approx(300e-6)


@pytest.mark.parametrize("values, words", [
    ({"scale": "120px/mm±200px/mm"}, r"scale: 120px/mm±200px/mm: the tolerance is too large"),
    ({"fps": "500±600"}, r"fps: 500±600: .*-700 to 1700 fps"),
    ({"density": "1000kg/m^3±2000kg/m^3"}, "density: 1000kg/m"),
    ({"temperature": "22C±300K"}, "temperature: 22C±300K"),
    ({"surface_tension": "72.8mN/m±100mN/m", "contact_angle": "75deg"}, "surface_tension: 72.8mN/m±100mN/m"),
    ({"pressure": "500Pa±600Pa"}, "pressure: 500Pa±600Pa"), ({"pressure": "500Pa±50.1%"}, "pressure: 500Pa±50.1%"),
    ({"height": "150um±200um"}, "height: 150um±200um"), ({"width": "1mm±2mm"}, "width: 1mm±2mm"),
    ({"contact_angle": "75deg±40deg", "surface_tension": "72.8mN/m"}, r"contact_angle: 75deg±40deg: .* 155 deg"),
    ({"tube": "1cm±2cm:125um"}, "tube: length 1cm±2cm"), ({"tube": ["1cm:125um", "2cm:100um±60um"]}, "tube: radius 100um±60um"),
    ({"inlet_offset": "0mm±10%"}, r"inlet_offset: .*% of a zero value is zero; give it in a unit")])
def test_a_tolerance_whose_95_percent_interval_leaves_the_valid_range_is_refused_at_parse_time(tmp_path, values, words):
    """The budget evaluates the model at value ± u: value ± 2u must be a valid input, from a flag or a sidecar."""
    flags = {k.replace("_", "-"): v for k, v in values.items()}
    with pytest.raises((SetupError, UnitError), match=words.replace("_", "-")):
        build_setup({"height": "150um", **flags})
    video = tmp_path / "rec.avi"
    sidecar_path(video).write_text("".join(f"{k} = {v!r}\n" for k, v in {"height": "150um", **values}.items()))
    with pytest.raises((SetupError, UnitError), match=r"rec\.toml: " + words):
        resolve_setup(video, {})


def test_a_tolerance_within_the_valid_range_is_kept():
    s = build_setup({"height": "150um±74um", "pressure": "500Pa±50%", "contact_angle": "75deg±37deg",
                     "surface_tension": "72.8mN/m", "temperature": "95C±5K", "viscosity_tc": "-2%/K±1%/K",
                     "inlet_offset": "0mm±0.1mm"})
    assert s.tolerances == pytest.approx({"height": 74e-6, "pressure": 250.0, "contact_angle": math.radians(37),
                                          "temperature": 5.0, "viscosity_tc": 0.01, "inlet_offset": 1e-4})


def test_a_temperature_tolerance_must_stay_within_waters_viscosity_law_where_it_is_used():
    with pytest.raises(SetupError, match=r"temperature 95 °C ± 5 K: .*range of water's η\(T\)"):
        build_setup({"height": "150um", "temperature": "95C±5K"})
    assert build_setup({"height": "150um", "temperature": "95C±2K"}).tolerances == {"temperature": 2.0}
