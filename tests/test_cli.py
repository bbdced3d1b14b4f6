"""The command line through a subprocess: the main job, and every kind of bad input."""
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from recordings import make_recording

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_data" / "water_150um.avi"


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "frontrheo.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def assert_clean_error(proc, out: Path, words: str):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("error: ") and words in lines[-1], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


@pytest.mark.slow
def test_analyze_sample(tmp_path):
    out = tmp_path / "res"
    proc = run("analyze", SAMPLE, "--scale", "120px/mm", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "η =" in proc.stdout
    front = pd.read_csv(out / "front.csv")
    assert {"frame", "t_s", "x_mm", "x_err_mm"} <= set(front.columns)
    seg = pd.read_csv(out / "segments.csv")
    for col in ("x_mid_mm", "v_mm_s", "tau_w_Pa", "gamma_a_1_s", "n_prime", "gamma_w_1_s", "eta_mPa_s",
                "v_err_mm_s", "eta_err_mPa_s"):
        assert col in seg.columns
    summary = json.loads((out / "summary.json").read_text())
    assert summary["eta_Pa_s"] == pytest.approx(1e-3, rel=0.01)
    assert summary["inputs"]["height_um"] == pytest.approx(150)  # from the sidecar
    for key in ("version", "eta_stderr_Pa_s", "K_Pa_sn", "n", "r_squared", "mse_mm2", "frames", "fps",
                "px_per_mm", "frames_per_s_analysed"):
        assert key in summary
    truth = pd.read_csv(ROOT / "sample_data" / "water_150um.truth.csv").set_index("frame")
    err = front["x_mm"].to_numpy() - truth.loc[front["frame"], "x_mm"].to_numpy()
    assert np.sqrt(np.mean(err[3:] ** 2)) * 120 < 0.5  # px
    assert (out / "report.png").stat().st_size > 10_000


@pytest.mark.slow
def test_quiet_prints_nothing(tmp_path):
    proc = run("analyze", SAMPLE, "-o", tmp_path / "q", "--quiet")
    assert proc.returncode == 0 and proc.stdout == "" and proc.stderr == ""


@pytest.mark.slow
def test_without_pressure_reports_kinematics(tmp_path):
    rec = make_recording(tmp_path / "v.avi", frames=80)
    out = tmp_path / "nopressure"
    proc = run("analyze", rec.path, "--height", "150um", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "need --pressure" in proc.stdout or "needs --pressure" in proc.stdout
    seg = pd.read_csv(out / "segments.csv")
    assert "gamma_a_1_s" in seg and "tau_w_Pa" not in seg


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "empty.avi").write_bytes(b"")
    (d / "text.avi").write_text("not a video\n" * 100)
    make_recording(d / "dry.avi", x=np.full(30, np.nan), frames=30)
    make_recording(d / "still.avi", x=np.where(np.arange(40) < 15, np.nan, 2e-3), frames=40)
    return d


@pytest.mark.parametrize("name, args, words", [
    ("missing.avi", ["--height", "150um"], "no such file"),
    ("empty.avi", ["--height", "150um"], "empty"),
    ("text.avi", ["--height", "150um"], "not a video"),
    ("dry.avi", ["--height", "150um"], "no front"),
    ("still.avi", ["--height", "150um"], "never moves"),
    ("dry.avi", [], "height is required"),
    ("dry.avi", ["--height", "150"], "no unit"),
    ("dry.avi", ["--height", "150Pa"], "dimension"),
    ("dry.avi", ["--height=-150um"], "positive"),
    ("dry.avi", ["--height", "-150um"], "--height: -150um must be positive"),  # a value, not a flag
    ("dry.avi", ["--height", "150um", "--tube", "5cm"], "LENGTH:RADIUS"),
])
@pytest.mark.slow
def test_bad_input_is_one_line_error(bad_inputs, tmp_path, name, args, words):
    out = tmp_path / "out"
    assert_clean_error(run("analyze", bad_inputs / name, *args, "-o", out), out, words)


def _cut_recording(tmp_path, frames: int, kept: float):
    """A recording of ``frames`` frames cut to its first ``kept`` share of bytes, and an output folder."""
    rec = make_recording(tmp_path / "full.avi", frames=frames)
    cut = tmp_path / "cut.avi"
    cut.write_bytes(rec.path.read_bytes()[: int(rec.path.stat().st_size * kept)])
    return cut, tmp_path / "res"


@pytest.mark.slow
def test_truncated_video_is_analysed_with_a_warning(tmp_path):
    cut, out = _cut_recording(tmp_path, 110, 0.6)
    proc = run("analyze", cut, "--height", "150um", "--fps", "500", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "truncated" in proc.stderr
    assert (out / "summary.json").exists()


@pytest.mark.slow
def test_a_reader_that_stops_reading_ends_the_command_quietly(tmp_path):
    """``frontrheo inspect VIDEO | head -0``: the pipe closed before the summary is printed is
    no error of frontrheo's (no ``error: unexpected BrokenPipeError``), the shell's SIGPIPE status."""
    video = ROOT / "tests" / "data" / "wettingfront_example.mp4"
    proc = subprocess.Popen([sys.executable, "-m", "frontrheo.cli", "inspect", str(video), "-o", str(tmp_path / "i")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # the reader gone before the first line
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 141 and "error" not in err and "Exception" not in err, err


def test_a_video_cut_within_its_warm_up_is_refused_saying_so_and_warned_of_once(tmp_path):
    cut, out = _cut_recording(tmp_path, 40, 0.15)
    proc = run("analyze", cut, "--height", "150um", "--fps", "500", "-o", out)
    assert proc.returncode == 2 and not out.exists()
    assert proc.stderr.count("(truncated?)") == 1
    assert re.search(r"error: only \d frames read, no more than the 10 warm-up frames", proc.stderr)


@pytest.mark.parametrize("argv, key, value", [
    (["--inlet-offset", "-1mm"], "inlet_offset", "-1mm"), (["--scale", "-200px/mm"], "scale", "-200px/mm"),
    (["--inlet-offset", "-.5mm"], "inlet_offset", "-.5mm"), (["--viscosity-tc", "-2%/K"], "viscosity_tc", "-2%/K"),
])
def test_a_value_starting_with_minus_and_a_digit_is_the_options_value(argv, key, value):
    from frontrheo.cli import build_parser

    args = build_parser().parse_args(["analyze", "rec.avi", "--height", "150um", *argv])
    assert getattr(args, key) == value and args.video == "rec.avi"


def test_a_flag_is_still_a_flag_after_a_value_taking_option(capsys):
    from frontrheo.cli import build_parser

    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(["analyze", "rec.avi", "--height", "--quiet"])
    assert stop.value.code == 2 and "--height: expected one argument" in capsys.readouterr().err


@pytest.mark.parametrize("flags, message", [
    ({"segment": "0mm"}, "--segment: 0mm must be positive"),
    ({"fps": "-5"}, "--fps: -5 must be positive"),
    ({"height": "5cm"}, "--height: 5cm is outside the range frontrheo accepts"),
])
def test_an_out_of_range_flag_names_the_flag_and_the_value_as_typed(flags, message):
    from frontrheo.config import parse_values
    from frontrheo.errors import SetupError

    with pytest.raises(SetupError) as err:
        parse_values(flags)
    assert str(err.value).startswith(message)
