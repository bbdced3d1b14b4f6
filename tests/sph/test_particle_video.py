"""Videos drawn from the particles (sph.particle_view, sph render): the liquid's share of a pixel
against blocks of known thickness, a slice's video whose tracked front follows the particle
trace, frontrheo analyze on it with no flags (and without the scale: the scale from the
slice's walls, its height apart), frame rates the run's frames allow, and the flow-curve plot of a segment whose n′
makes γ̇_w negative (the 'xerr must not contain negative values' crash)."""
import json
import tomllib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from frontrheo.synthetic import Look
from sph.particle_view import liquid_fill

CASES = Path(__file__).resolve().parents[2] / "sph" / "cases" / "channel"
DS = 20e-6


def _block(dim, x_end, height, width):
    """Lattice particles filling x in [0, x_end], the height (y) up to ``height``, z across ``width``."""
    axes = [(np.arange(round(x_end / DS)) + 0.5) * DS, (np.arange(round(height / DS)) + 0.5) * DS]
    if dim == 3:
        axes.append((np.arange(round(width / DS)) + 0.5) * DS)
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)


@pytest.mark.parametrize("dim, filled", [(3, 1.0), (3, 1 / 3), (2, 1.0)],
                         ids=["3D, full height", "3D, a third of the height", "2D slice"])
def test_the_fill_is_the_liquids_thickness_over_the_height(dim, filled):
    b, w, s = 300e-6, 1e-3, 100e3  # 100 px/mm: 2 px per spacing
    across = w if dim == 3 else b
    look = Look(width_px=200, height_px=160, px_per_m=s, channel_width=across, inlet_offset=-0.5e-3)
    x = _block(dim, 1.2e-3, filled * b if dim == 3 else b, w)
    fill = liquid_fill(x, dim, DS, b, 1.8 * DS, look)
    rows = np.abs(np.arange(160) - 79.5) < 0.5 * across * s - 1  # inside the drawn channel
    # the liquid from the inlet (the frame's column 50) to 1.2 mm (column 170)
    bulk = fill[rows][:, 70:150]
    assert np.all(np.abs(bulk - filled) < 0.02 * filled)
    assert np.all(fill[:, :40] < 1e-6) and np.all(fill[:, 180:] < 1e-6)  # dry beyond the support
    assert np.all(fill[~rows] <= 1.0)
    # the free surface at 1.2 mm reads half the bulk's share, within a pixel of it
    profile = fill[rows].mean(axis=0)
    edge = np.interp(0.5 * filled, profile[175:160:-1], np.arange(175, 160, -1))
    assert edge == pytest.approx(170.0 - 0.5, abs=1.0)


@pytest.fixture(scope="module")
def slice_run(tmp_path_factory):
    from sph.case import parse_case
    from sph.channel.simulation import run_channel

    data = tomllib.loads((CASES / "water_300um.toml").read_text())
    data.update(spacing="30um", end_position="1.2mm", output={"frame_rate": "2000fps"})
    data["channel"].update(length="1.6mm", tube=["6cm:250um"])
    out = tmp_path_factory.mktemp("video") / "slice.h5"
    run_channel(parse_case(data, "tiny"), out, init=False)
    return out


@pytest.mark.slow
def test_a_slices_video_is_drawn_from_its_particles_and_tracks_their_front(slice_run, tmp_path, capsys):
    import cv2
    import h5py

    from frontrheo.cli import main as frontrheo
    from frontrheo.compare import compare
    from frontrheo.runfile import read_run
    from sph.cli import main as sph
    from sph.render import LEAD_IN_FRAMES

    with h5py.File(slice_run, "r") as f:
        frames = len(f["frames"])
        times = np.array([f["frames"][k].attrs["time_s"] for k in sorted(f["frames"])])
    assert frames >= 10 and np.all(np.diff(times) > 0)
    np.testing.assert_allclose(times, np.arange(frames) / 2000.0, atol=2e-5)  # each within a step of k/fps
    video_path = tmp_path / "slice.tif"  # an AVI keeps at most 1000 fps
    assert sph(["render", str(slice_run), "-o", str(video_path), "--quiet"]) == 0
    ok, stack = cv2.imreadmulti(str(video_path))
    assert ok and len(stack) == LEAD_IN_FRAMES + frames
    run = read_run(slice_run)
    assert run.rendering.fps == 2000.0 and run.extra["video_drawn_from"] == "particles"
    # the image pipeline against the particle trace, on a video of the particles' meniscus
    comp = compare(slice_run)
    assert comp.tracker["rms_px"] < 1.0 and abs(comp.tracker["bias_px"]) < 0.5
    video = comp.estimates.set_index("source").loc["sim video (image pipeline)"]
    # frontrheo analyze VIDEO with no flags reads the sidecar: compare's estimate
    capsys.readouterr()
    assert frontrheo(["analyze", str(video_path), "-o", str(tmp_path / "an"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "an" / "summary.json").read_text())
    assert summary["eta_Pa_s"] * 1e3 == pytest.approx(video["eta_mPa_s"], rel=1e-9)
    assert summary["K_Pa_sn"] == pytest.approx(video["K_Pa_sn"], rel=1e-9)
    # a slice's recipe without its scale: the walls the slice's video shows are its height b
    # apart (not the width w, which read the scale 3.3× low and η 0.29 mPa·s), so the scale
    # from them is the rendering's within the walls' sub-pixel error
    (tmp_path / "bare").mkdir()
    bare = tmp_path / "bare" / "slice.tif"
    bare.write_bytes(video_path.read_bytes())
    text = video_path.with_suffix(".toml").read_text()
    bare.with_suffix(".toml").write_text("".join(l for l in text.splitlines(True) if not l.startswith("scale")))
    status = frontrheo(["analyze", str(bare), "-o", str(tmp_path / "bare_out"), "--quiet"])
    err = capsys.readouterr().err
    assert status == 0 and not err, err
    walls = json.loads((tmp_path / "bare_out" / "summary.json").read_text())
    assert walls["scale_source"] == "channel walls"
    assert walls["px_per_mm"] == pytest.approx(run.rendering.px_per_m * 1e-3, rel=0.02)
    assert walls["eta_Pa_s"] == pytest.approx(summary["eta_Pa_s"], rel=0.02)


@pytest.mark.slow
def test_render_takes_the_runs_frames_or_every_mth(slice_run, tmp_path, capsys):
    import cv2

    from sph.cli import main as sph
    from sph.render import LEAD_IN_FRAMES

    video = tmp_path / "half.avi"
    assert sph(["render", str(slice_run), "-o", str(video), "--fps", "1000", "--quiet"]) == 0
    import h5py

    with h5py.File(slice_run, "r") as f:
        frames = len(f["frames"])
    assert int(cv2.VideoCapture(str(video)).get(cv2.CAP_PROP_FRAME_COUNT)) == LEAD_IN_FRAMES + len(range(0, frames, 2))
    capsys.readouterr()
    assert sph(["render", str(slice_run), "-o", str(tmp_path / "odd.avi"), "--fps", "700", "--quiet"]) == 2
    assert "every m-th" in capsys.readouterr().err


@pytest.mark.slow
def test_an_sph_run_without_frames_shows_its_trace_and_says_so(tmp_path, caplog):
    """A run file of the sph-2d contract without /frames: its video can only be the trace's."""
    from dataclasses import replace

    from frontrheo.runfile import lumped_run, read_run, write_run
    from sph.render import render_run

    run = lumped_run(np.linspace(0, 0.16, 400), 150e-6, 1e-3, 500.0, (), {"model": "newtonian", "viscosity_Pa_s": 1e-3})
    path = write_run(tmp_path / "run.h5", replace(run, generator="sph-2d"))
    with caplog.at_level("WARNING", logger="sph.render"):
        render_run(path, tmp_path / "v.avi", px_per_m=100e3, size=(480, 160))
    assert "no particle frames" in caplog.text and "frame_rate" in caplog.text
    assert read_run(path).extra["video_drawn_from"] == "trace"


def test_a_segment_with_a_negative_wall_shear_rate_is_plotted(tmp_path):
    """frontrheo.report.plot_flow_curve: γ̇_w = γ̇_a (2n′+1)/(3n′) is negative for −½ < n′ < 0 (a
    flow curve whose fitted slope turns over), and so is its error γ̇_w × (relative error):
    matplotlib refused the negative xerr ('xerr' must not contain negative values)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from frontrheo.report import plot_flow_curve

    seg = pd.DataFrame({"gamma_a_1_s": [100.0, 200.0, 400.0], "tau_w_Pa": [1.0, 1.5, 1.4],
                        "gamma_w_1_s": [110.0, 230.0, -300.0], "gamma_w_err_1_s": [5.0, 8.0, -12.0],
                        "tau_w_err_Pa": [0.01, 0.01, 0.02]})
    fig, ax = plt.subplots()
    plot_flow_curve(ax, SimpleNamespace(segments=seg, fits={}))
    fig.savefig(tmp_path / "flow.png")
    plt.close(fig)
