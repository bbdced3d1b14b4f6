"""Time comes from frame numbers: missing images keep their gap, duplicates are refused."""
import json
import os
import shutil

import pytest

from frontrheo.cli import main
from frontrheo.errors import VideoError
from frontrheo.video import open_frames
from recordings import make_recording

SIDECAR = ('height = "150um"\npressure = "500Pa"\ntube = ["1cm:125um"]\ninlet_offset = "0.5mm"\n'
           'fps = 500\nscale = "100px/mm"\n')


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    folder = tmp_path_factory.mktemp("seq") / "frames"
    make_recording(folder, frames=100)
    (folder.parent / "frames.toml").write_text(SIDECAR)
    return folder


def _eta(folder, out):
    assert main(["analyze", str(folder), "-o", str(out), "--quiet"]) == 0
    return json.loads((out / "summary.json").read_text())["eta_Pa_s"]


@pytest.mark.slow
def test_every_second_image_missing_keeps_the_time(frames, tmp_path):
    half = tmp_path / "frames"
    shutil.copytree(frames, half)
    shutil.copy(frames.parent / "frames.toml", tmp_path / "frames.toml")
    for k, p in enumerate(sorted(half.iterdir())):
        if k % 2:
            p.unlink()
    src = open_frames(half)
    list(src)
    assert src.numbers[:4] == [0, 2, 4, 6] and src.renumbered == len(src.numbers) - 1
    assert _eta(half, tmp_path / "half") == pytest.approx(_eta(frames, tmp_path / "full"), rel=2e-3)
    assert _eta(half, tmp_path / "half") == pytest.approx(1e-3, rel=5e-3)


def test_two_images_of_one_number_are_refused(frames, tmp_path):
    folder = tmp_path / "dup"
    shutil.copytree(frames, folder)
    first = sorted(folder.iterdir())[5]
    shutil.copy(first, folder / "img_5.png")  # frame_00005.png is there too
    with pytest.raises(VideoError, match="both carry frame number 5"):
        open_frames(folder)


def test_truncated_tiff_is_read_up_to_the_break(tmp_path):
    stack = make_recording(tmp_path / "s.tif", frames=90).path
    data = stack.read_bytes()
    (tmp_path / "t.tif").write_bytes(data[: int(len(data) * 0.7)])
    src = open_frames(tmp_path / "t.tif")
    n = sum(1 for _ in src)
    assert src.truncated and 0.6 * 90 < n < 0.72 * 90 and src.n_frames == 90


@pytest.mark.parametrize("skipped", [1000, 2])  # read past every gap; seek past gaps over 2 frames
def test_frames_read_at_are_the_iterations(water_avi, monkeypatch, skipped):
    """The survey's frames by index (read past or sought, among JPEG packets) are the very
    frames the tracker iterates, including the first ones (where a seek lands a frame late)."""
    import numpy as np

    import frontrheo.video

    monkeypatch.setattr(frontrheo.video, "PACKETS_SKIPPED", skipped)
    source = open_frames(water_avi.path)
    assert source.codec == "MJPG"
    frames = list(source.frames())
    indices = [0, 1, 2, 5, 6, 20, len(frames) - 1]
    for i, frame in zip(indices, open_frames(water_avi.path).read_at(indices), strict=True):
        assert np.array_equal(frame, frames[i]), i
