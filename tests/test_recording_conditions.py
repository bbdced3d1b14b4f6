"""Recordings as filmed: each condition of frontrheo.synthetic_conditions gives η within 1 %
with the flags a user passes, and the real footage is followed to its last frame."""

import numpy as np
import pytest

from frontrheo.analysis import analyze_video
from frontrheo.benchmarks.real_footage import REAL_FOOTAGE as REAL, row_jump_reference
from frontrheo.config import build_setup
from frontrheo.errors import TrackingError
from frontrheo.synthetic import Look, render_frames, write_video
from frontrheo.synthetic_conditions import ETA_TRUE, conditions, in_view, render

LOOK = Look(width_px=640, height_px=480, px_per_m=100e3)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(conditions(LOOK.px_per_m)))
def test_condition_gives_eta_within_one_percent(name, tmp_path):
    truth, flags, drawn = render(name, tmp_path / "c.avi", LOOK, frames=90)
    a = analyze_video(tmp_path / "c.avi", build_setup(flags))
    assert a.rheology.fits["newtonian"].params["eta"] == pytest.approx(ETA_TRUE, rel=0.01)
    want = set(in_view(truth, drawn))
    assert len(want & set(a.rheology.trace.frame.tolist())) >= 0.95 * len(want)
    x_true = truth.set_index("frame").loc[a.track.frame, "x_px"].to_numpy()  # along the channel, from the edge
    # the faint front's noise (σ = its contrast) adds 0.6 px of scatter to the +0.35 px offset of
    # every condition's tip: 0.51 px measured (docs/validation.md)
    assert np.median(np.abs(a.track.x_px - x_true)) < (0.6 if name == "faint" else 0.5)
    assert a.direction == drawn.direction


@pytest.mark.slow
def test_real_footage_is_followed_to_its_last_frame():
    """JSS95/WettingFront's sample, as filmed: a front rising through a porous sheet, no
    walls, a brightening background. Its own project's tracker, the row of the largest jump
    of the row-mean grey level, is the reference."""
    ref = row_jump_reference(REAL)
    a = analyze_video(REAL, build_setup({"height": "300um", "scale": "20px/mm"}))
    assert a.direction == "up" and not a.track.band.found
    assert a.track.frame[-1] == len(ref) - 1
    assert np.median(np.abs(a.track.x_px - ref[a.track.frame])) <= 3.0


@pytest.mark.slow
def test_no_walls_without_a_scale_stops_before_tracking(tmp_path):
    render("no walls", tmp_path / "c.avi", LOOK, frames=60)
    read = []
    with pytest.raises(TrackingError, match="pass --scale"):
        analyze_video(tmp_path / "c.avi", build_setup({"height": "150um"}), progress=lambda k, n: read.append(k))
    assert read == []


@pytest.mark.slow
def test_a_speck_that_moves_a_few_px_is_not_a_front(tmp_path):
    """Dust crawling 7 px along the channel, no liquid: refused, saying how far it moved."""
    look = LOOK.with_(dust=0)
    frames = []
    for k, f in enumerate(render_frames(np.full(80, np.nan), look)):
        f = f.copy()
        if k > 20:
            x0 = 40 + int(7 * (k - 20) / 60)
            f[200:215, x0:x0 + 6] = 40  # a dark blob in the channel
        frames.append(f)
    write_video(tmp_path / "speck.avi", frames, 500.0, look)
    with pytest.raises(TrackingError, match="no front found|moved"):
        analyze_video(tmp_path / "speck.avi", build_setup({"height": "150um", "pressure": "500Pa"}))


@pytest.mark.slow
def test_inspect_shows_what_analyze_will_see(tmp_path):
    from frontrheo.cli import main
    import subprocess
    import sys
    out = tmp_path / "ins"
    proc = subprocess.run([sys.executable, "-m", "frontrheo.cli", "inspect", str(REAL), "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "axis vertical" in proc.stdout and "moves up" in proc.stdout and "pass --scale" in proc.stdout
    assert (out / "inspect.png").stat().st_size > 20_000
    assert main(["inspect", str(REAL), "-o", str(out), "--quiet"]) == 0  # its own folder is replaced


@pytest.mark.slow
def test_real_footage_at_a_fifth_of_its_contrast_is_tracked_as_at_full(tmp_path):
    """The sample with its contrast cut to a fifth (the front ≈ 19 grey levels) under noise
    σ = 3: followed from soon after the warm-up, where the clean recording is. Its slow front's
    noise steps back often but never far (it was refused as not advancing consistently), and
    the liquid's step is measured on what entered, not on the strip wet from the start."""
    import cv2

    clean = analyze_video(REAL, build_setup({"height": "300um", "scale": "20px/mm"})).track
    source = cv2.VideoCapture(str(REAL))
    writer = cv2.VideoWriter(str(tmp_path / "faint.avi"), cv2.VideoWriter_fourcc(*"MJPG"), source.get(5),
                             (int(source.get(3)), int(source.get(4))))
    rng = np.random.default_rng(0)
    while True:
        ok, frame = source.read()
        if not ok:
            break
        faint = 200 + 0.2 * (frame.astype(np.float32) - 200) + rng.normal(0, 3, frame.shape)
        writer.write(np.clip(faint, 0, 255).astype(np.uint8))
    writer.release()
    a = analyze_video(tmp_path / "faint.avi", build_setup({"height": "300um", "scale": "20px/mm"}))
    assert a.direction == "up"
    assert len(a.track.frame) >= 0.9 * len(clean.frame)
    ref = dict(zip(clean.frame.tolist(), clean.x_px))
    assert np.median(np.abs([x - ref[k] for k, x in zip(a.track.frame.tolist(), a.track.x_px)])) < 0.5
