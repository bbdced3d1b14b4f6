"""`sph render`: a run's trace becomes a video that frontrheo analyses like a recording."""
import numpy as np
import pytest

from frontrheo.analysis import analyze_video
from frontrheo.runfile import lumped_run, read_run, write_run
from frontrheo.theory import Tube
from sph.render import LEAD_IN_FRAMES, render_run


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
