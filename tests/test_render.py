"""`sph render`: a run's trace becomes a video that frontrheo analyses like a recording, with
its sidecar; bad flags and outputs it must not replace are refused, and nothing partial is left."""
import json
import subprocess
import sys

import numpy as np
import pytest

from frontrheo.analysis import analyze_video
from frontrheo.runfile import lumped_run, read_run, write_run
from frontrheo.theory import Tube
from sph.render import LEAD_IN_FRAMES, render_run


@pytest.mark.slow
def test_rendered_lumped_run_gives_back_its_viscosity(tmp_path):
    run = lumped_run(np.linspace(0, 0.16, 400), 150e-6, 1e-3, 500.0, (Tube(0.01, 125e-6),),
                     {"model": "newtonian", "viscosity_Pa_s": 1e-3})
    path = write_run(tmp_path / "run.h5", run)
    r = render_run(path, tmp_path / "run.avi", px_per_m=100e3, fps=500.0, size=(480, 160))
    back = read_run(path)
    assert back.rendering.path == tmp_path / "run.avi" and back.rendering.fps == 500.0
    assert back.rendering.t0_s == pytest.approx(-LEAD_IN_FRAMES / 500.0)
    a = analyze_video(back.rendering.path, back.setup(fps=r.fps, scale=r.px_per_m))
    assert a.rheology.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.01)
    # positions: the video's time axis starts LEAD_IN_FRAMES before the trace
    t_run = a.rheology.trace.t + r.t0_s
    x_true = np.interp(t_run, run.t_s, run.x_m)
    assert np.sqrt(np.mean((a.rheology.trace.x - x_true)[3:] ** 2)) * r.px_per_m < 0.5


def test_channel_must_fit_the_frame(tmp_path):
    run = lumped_run(np.linspace(0, 0.1, 50), 150e-6, 1e-3, 500.0, (), {"model": "newtonian", "viscosity_Pa_s": 1e-3})
    path = write_run(tmp_path / "run.h5", run)
    with pytest.raises(ValueError, match="does not fit"):
        render_run(path, tmp_path / "v.avi", px_per_m=200e3, size=(800, 150))


# ---------------------------------------------------------------- against misuse
def _lumped(tmp_path, name="run.h5"):
    run = lumped_run(np.linspace(0, 0.16, 400), 150e-6, 1e-3, 500.0, (Tube(0.01, 125e-6),),
                     {"model": "newtonian", "viscosity_Pa_s": 1e-3, "surface_tension_N_m": 0.07,
                      "contact_angle_deg": 60.0})
    return write_run(tmp_path / name, run)


def _render(capsys, *args) -> tuple[int, str]:
    """``sph render ARGS`` (sph.cli.main, in this process): its exit status and stderr."""
    from sph.cli import main

    capsys.readouterr()
    status = main(["render", *map(str, args)])
    return status, capsys.readouterr().err


def _one_line(result, message):
    status, err = result
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err


@pytest.mark.parametrize("flags, message", [
    (["--fps", "0"], "--fps 0 is outside the range (0, 1e+06] fps"),
    (["--fps", "nan"], "--fps 'nan'"),
    (["--fps", "2000"], "an AVI keeps at most 1000 fps"),
    (["--fps", "5"], "give 1 frames of the front, and its analysis needs at least 5"),
    (["--scale", "0px/mm"], "--scale 0 px/mm must be positive"),
    (["--scale", "1e-9px/mm"], "1e-09 px wide; the tracker needs at least 20 px"),
    (["--scale", "150"], "--scale '150'"),
    (["--size", "640"], "must be WIDTHxHEIGHT"),
    (["--size", "100000x100000"], "each side must be 16-8192 px"),
    (["--size", "8000x8000", "--scale", "1000px/mm", "--fps", "1000"], "a video may hold; lower --fps or --size"),
    (["--inlet-offset=-1mm"], "--inlet-offset -1 mm must be ≥ 0"),
    (["--inlet-offset", "-1mm"], "--inlet-offset -1 mm must be ≥ 0"),  # a value, not a flag
    (["--inlet-offset", "1m"], "the front is in view (1000-1004 mm from the inlet) in 0 frames"),
    (["--inlet-offset", "9mm"], "frames, and its analysis needs at least 5: change --inlet-offset"),
])
def test_bad_render_flags_are_one_line_and_write_nothing(tmp_path, capsys, flags, message):
    path = _lumped(tmp_path)
    before = path.read_bytes()
    _one_line(_render(capsys, path, "-o", tmp_path / "run.avi", "--quiet", *flags), message)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]
    assert path.read_bytes() == before  # no zero scale (or anything else) recorded in the run file


@pytest.mark.parametrize("suffix", [".avi", ".tif", ""])
@pytest.mark.parametrize("failure", [RuntimeError, KeyboardInterrupt])
def test_an_interrupted_video_leaves_no_file(tmp_path, suffix, failure):
    from frontrheo.synthetic import Look, render_frames, write_video

    look = Look(width_px=64, height_px=48, px_per_m=20e3)

    def frames():
        for k, frame in enumerate(render_frames(np.linspace(0, 2e-3, 10), look)):
            if k == 5:
                raise failure("midway")
            yield frame

    with pytest.raises(failure):
        write_video(tmp_path / f"video{suffix}", frames(), 100.0, look)
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_render_leaves_no_video_and_an_unchanged_run(tmp_path):
    path = _lumped(tmp_path)
    before = path.read_bytes()

    def interrupt(frame, total):
        if frame == 30:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_run(path, tmp_path / "run.avi", px_per_m=100e3, size=(480, 160), progress=interrupt)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"] and path.read_bytes() == before


@pytest.mark.slow
def test_outputs_that_sph_render_did_not_write_are_kept(tmp_path, capsys):
    path = _lumped(tmp_path)
    case = tmp_path / "run.toml"  # e.g. the case file of `sph run run.toml -o run.h5`
    case.write_text('scene = "channel"\n')
    _one_line(_render(capsys, path, "-o", tmp_path / "run.avi", "--quiet"), "run.toml exists and was not written")
    assert case.read_text() == 'scene = "channel"\n' and not (tmp_path / "run.avi").exists()
    mine = tmp_path / "mine.avi"
    mine.write_bytes(b"my recording")
    _one_line(_render(capsys, path, "-o", mine, "--quiet"), "has no sidecar of sph render's beside it")
    assert mine.read_bytes() == b"my recording" and not (tmp_path / "mine.toml").exists()
    (tmp_path / "folder.avi").mkdir()
    for out, message in [(tmp_path / "folder.avi", "is a folder"), (tmp_path / "run.png", "a video's name ends in"),
                         (tmp_path / "no" / "run.avi", "does not exist")]:
        _one_line(_render(capsys, path, "-o", out, "--quiet"), message)
    video = tmp_path / "video.avi"
    for fps in ("500", "250"):  # its own video and sidecar are replaced
        assert _render(capsys, path, "-o", video, "--quiet", "--fps", fps, "--scale", "100px/mm",
                       "--size", "480x160")[0] == 0
    assert read_run(path).rendering.fps == 250 and "fps = 250.0" in (tmp_path / "video.toml").read_text()


@pytest.mark.slow
def test_a_video_beside_another_videos_sidecar_is_kept(tmp_path, capsys):
    """a.toml, sph render's sidecar of a.tif, does not make a user's a.avi sph render's."""
    path = _lumped(tmp_path)
    args = ["--quiet", "--scale", "100px/mm", "--size", "480x160"]
    assert _render(capsys, path, "-o", tmp_path / "a.tif", *args)[0] == 0
    sidecar = (tmp_path / "a.toml").read_text()
    mine = tmp_path / "a.avi"
    mine.write_bytes(b"my recording")
    _one_line(_render(capsys, path, "-o", mine, *args), "is the sidecar sph render wrote for 'a.tif'")
    mine.unlink()
    _one_line(_render(capsys, path, "-o", mine, *args), "is the sidecar sph render wrote for 'a.tif'")
    assert (tmp_path / "a.toml").read_text() == sidecar and not mine.exists()


@pytest.mark.slow
def test_the_sidecar_lets_analyze_run_without_flags_and_agree_with_compare(tmp_path):
    from frontrheo.cli import main as frontrheo
    from frontrheo.compare import compare

    path = _lumped(tmp_path)
    video = tmp_path / "run.avi"
    r = render_run(path, video, px_per_m=100e3, fps=500.0, size=(480, 160))
    assert (tmp_path / "run.toml").read_text().startswith("# sph render:")
    assert frontrheo(["analyze", str(video), "-o", str(tmp_path / "res"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert (summary["fps"], summary["px_per_mm"], summary["scale_source"]) == (r.fps, 100.0, "given")
    assert summary["eta_Pa_s"] == pytest.approx(1e-3, rel=0.01)
    line = compare(path).estimates.set_index("source").loc["sim video (image pipeline)"]
    assert summary["eta_Pa_s"] * 1e3 == pytest.approx(line["eta_mPa_s"], rel=1e-9)


@pytest.mark.slow
def test_render_imports_no_taichi(tmp_path):
    path = _lumped(tmp_path)
    code = ("import sys; from sph.cli import main; "
            f"assert main(['render', {str(path)!r}, '-o', {str(tmp_path / 'run.avi')!r}, '--quiet', "
            "'--scale', '100px/mm', '--size', '480x160']) == 0; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'taichi'))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_a_slice_sidecar_reads_back_as_the_setup_compare_analyses_it_with(tmp_path):
    """The sidecar of an sph2d run that carries inertia holds the channel without side walls
    and the fluid's density: frontrheo analyze reads back compare's analysis_setup exactly."""
    import tomllib
    from dataclasses import replace

    from frontrheo.compare import analysis_setup
    from frontrheo.config import build_setup
    from frontrheo.runfile import Rendering
    from sph.render import sidecar_text

    run = lumped_run(np.linspace(0, 0.03, 40), 300e-6, 1e-3, 500.0, (Tube(0.01, 250e-6),),
                     {"model": "newtonian", "viscosity_Pa_s": 1e-3, "density_kg_m3": 998.0})
    run = replace(run, generator="sph-2d", front_model="inertia")
    r = Rendering(fps=2000.0, path=tmp_path / "run.avi", inlet_offset_m=1e-4, px_per_m=2e5)
    back = build_setup(tomllib.loads(sidecar_text(run, r, "run.h5")))
    expected = analysis_setup(run, fps=r.fps, inlet_offset=r.inlet_offset_m, scale=r.px_per_m)
    assert back == expected and not back.side_walls and back.density == 998.0 and back.front_model == "auto"


def test_a_run_that_did_not_complete_is_not_rendered(tmp_path, capsys):
    import h5py

    run = _lumped(tmp_path)
    with h5py.File(run, "a") as f:
        f.attrs["completed"] = False  # as an sph run's file is until it completes
    video = tmp_path / "run.avi"
    _one_line(_render(capsys, run, "-o", video, "--quiet"), "the run did not complete (completed = false)")
    assert not video.exists() and not (tmp_path / "run.toml").exists()
    with h5py.File(run, "a") as f:
        f.attrs["completed"] = True
    assert _render(capsys, run, "-o", video, "--quiet")[0] == 0 and video.exists()
