"""frontrheo compare: sim vs theory vs experiment, the same rheology code, the tracker check."""
import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from frontrheo.analysis import analyze_video
from frontrheo.cli import main
from frontrheo.compare import compare, format_comparison, write_comparison
from frontrheo.output import write_results
from frontrheo.runfile import Rendering, lumped_run, write_run
from frontrheo.synthetic import Look, render_frames, synthesize
from frontrheo.theory import Tube

WATER = {"model": "newtonian", "viscosity_Pa_s": 1.0e-3, "density_kg_m3": 998.0}
GEOMETRY = dict(height_m=150e-6, width_m=1e-3, pressure_Pa=500.0, tube=(Tube(0.01, 125e-6),))
LOOK = Look(width_px=400, height_px=160, px_per_m=100e3, inlet_offset=3e-4)
FPS = 400.0


@pytest.fixture(scope="module")
def lumped(tmp_path_factory):
    """A lumped-model run.h5 (water, 150 µm, 500 Pa) over 0.15 s."""
    run = lumped_run(np.linspace(0.0, 0.15, 301), fluid=WATER, **GEOMETRY)
    return run, write_run(tmp_path_factory.mktemp("run") / "run.h5", run)


def _frames(run, t0: float, n: int = 70):
    """Frames of the run's front from trace time t0 (dry before the front leaves the inlet)."""
    t = t0 + np.arange(n) / FPS
    x = np.where(t >= 0, np.interp(t, run.t_s, run.x_m), np.nan)
    return t, x


@pytest.mark.parametrize("method, x0_m, t0_s", [("closed-form", 0.0, 0.0), ("ode", 0.0, 0.0),
                                                ("ode", 1e-3, 0.02)])
def test_lumped_run_against_its_own_theory(tmp_path, method, x0_m, t0_s):
    run = lumped_run(np.linspace(t0_s, 0.15, 301), fluid=WATER, method=method, x0_m=x0_m, t0_s=t0_s, **GEOMETRY)
    comp = compare(write_run(tmp_path / "run.h5", run))
    pair = comp.pairs.set_index("pair").loc["sim vs theory"]
    assert pair["r_squared"] == pytest.approx(1.0, abs=1e-12)
    assert pair["mse_mm2"] < 1e-12 and pair["n_points"] == 301
    sim = comp.estimates.set_index("source").loc["sim trace"]
    assert sim["fluid"] == "newtonian"
    assert sim["eta_mPa_s"] == pytest.approx(1.0, rel=1e-6)
    assert comp.sim.segments["eta_mPa_s"].to_numpy() == pytest.approx(1.0, rel=1e-4)


def test_perturbed_trace_gives_the_hand_computed_mse(tmp_path, lumped):
    run, _ = lumped
    delta_mm = 0.01 * (-1.0) ** np.arange(len(run.t_s))  # ±10 µm, alternating
    perturbed = replace(run, x_m=run.x_m + delta_mm * 1e-3)
    comp = compare(write_run(tmp_path / "perturbed.h5", perturbed))
    pair = comp.pairs.set_index("pair").loc["sim vs theory"]
    assert pair["mse_mm2"] == pytest.approx(1.0e-4, rel=1e-9)  # mean of (±0.01 mm)²
    x_mm = perturbed.x_m * 1e3
    r2 = 1 - len(x_mm) * 1e-4 / np.sum((x_mm - x_mm.mean()) ** 2)
    assert pair["r_squared"] == pytest.approx(r2, rel=1e-12)


def test_power_law_run_is_recovered_by_the_same_rheology_code(tmp_path):
    xanthan = {"model": "power-law", "K_Pa_sn": 0.1, "n": 0.6}
    run = lumped_run(np.linspace(0.0, 0.5, 401), 300e-6, 1e-3, 500.0, (Tube(0.01, 250e-6),), xanthan)
    comp = compare(write_run(tmp_path / "xanthan.h5", run))
    sim = comp.estimates.set_index("source").loc["sim trace"]
    assert sim["fluid"] == "power-law"
    assert sim["K_Pa_sn"] == pytest.approx(0.1, rel=1e-4) and sim["n"] == pytest.approx(0.6, rel=1e-4)


@pytest.mark.slow
def test_experiments_are_averaged_and_compared(tmp_path, lumped):
    """Three synthetic recordings of the run's setup (different entry times and noise)."""
    run, path = lumped
    setup = run.setup(fps=FPS, inlet_offset=LOOK.inlet_offset)
    results = []
    for k in range(3):
        t, x = _frames(run, -(12 + 3 * k) / FPS)
        video = tmp_path / f"exp{k}.avi"
        synthesize(video, t, x, LOOK.with_(seed=k), FPS)
        results.append(write_results(analyze_video(video, setup), tmp_path / f"exp{k}"))
    comp = compare(path, results)
    pairs = comp.pairs.set_index("pair")
    assert comp.exp_front["n_replicates"].iloc[0] == 3
    assert pairs.loc["exp vs theory", "r_squared"] > 0.999
    assert pairs.loc["sim vs exp", "r_squared"] > 0.999
    assert pairs.loc["exp vs theory", "mse_mm2"] < 1e-3  # ≈ 3 px RMS at 100 px/mm
    mean = comp.estimates.set_index("source").loc["exp mean ± std"]
    assert mean["eta_mPa_s"] == pytest.approx(1.0, rel=0.02) and mean["eta_std_mPa_s"] < 0.01
    assert set(comp.exp) == {"exp0", "exp1", "exp2"}
    out = write_comparison(comp, tmp_path / "cmp")
    segments = pd.read_csv(out / "exp_segments.csv")
    assert set(segments["experiment"]) == set(comp.exp) and "eta_mPa_s" in segments
    assert pd.read_csv(out / "exp_front.csv")["n_replicates"].iloc[0] == 3


@pytest.mark.slow
@pytest.mark.parametrize("held", [False, True], ids=["video file", "frames in run.h5"])
def test_rendered_video_goes_through_the_image_pipeline(tmp_path, lumped, held):
    run, _ = lumped
    t0 = -12 / FPS
    t, x = _frames(run, t0)
    if held:  # scale not given: calibrated from the channel walls, as for a recording
        rendered = replace(run, rendering=Rendering(FPS, None, t0, LOOK.inlet_offset))
        path = write_run(tmp_path / "run.h5", rendered, frames=np.stack(list(render_frames(x, LOOK))))
    else:
        synthesize(tmp_path / "render.avi", t, x, LOOK, FPS)
        rendered = replace(run, rendering=Rendering(FPS, "render.avi", t0, LOOK.inlet_offset, LOOK.px_per_m))
        path = write_run(tmp_path / "run.h5", rendered)
    comp = compare(path)
    tk = comp.tracker
    assert tk["frames_compared"] > 40
    assert tk["scale_source"] == ("channel walls" if held else "given")
    assert tk["px_per_mm"] == pytest.approx(100.0, rel=0.01)
    # sub-pixel tip with the true scale; the wall calibration's scale error adds ∝ x
    assert tk["rms_px"] < (2.5 if held else 0.6) and abs(tk["bias_px"]) < (2.5 if held else 0.6)
    assert tk["eta_mPa_s"] == pytest.approx(1.0, rel=0.01)


@pytest.mark.slow
def test_cli_writes_and_prints_the_table(tmp_path, lumped, capsys):
    _, path = lumped
    out = tmp_path / "cmp"
    assert main(["compare", "--sim", str(path), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "sim vs theory" in printed and "MSE mm²" in printed
    assert {p.name for p in out.iterdir()} == {"comparison.csv", "estimates.csv", "sim_front.csv",
                                               "sim_segments.csv", "comparison.json", "compare.png",
                                               ".frontrheo.json"}
    table = pd.read_csv(out / "comparison.csv")
    assert list(table.columns) == ["pair", "mse_mm2", "r_squared", "n_points"]
    doc = json.loads((out / "comparison.json").read_text())
    assert doc["generator"] == "lumped" and doc["pairs"][0]["r_squared"] == pytest.approx(1.0)


@pytest.mark.slow
def test_segment_length_sets_the_segments(tmp_path, lumped):
    _, path = lumped
    default = compare(path).sim.segments
    assert main(["compare", "--sim", str(path), "--segment", "0.25mm", "-o", str(tmp_path / "c"), "--quiet"]) == 0
    short = pd.read_csv(tmp_path / "c" / "sim_segments.csv")
    widths = (short["x_hi_mm"] - short["x_lo_mm"]).to_numpy()
    assert widths == pytest.approx(0.25) and len(short) >= 4 * len(default) - 1
    assert short["eta_mPa_s"].to_numpy() == pytest.approx(1.0, rel=1e-4)


@pytest.mark.parametrize("args, message", [
    (["--sim", "{tmp}/absent.h5"], "no such run file"),
    (["--sim", "{run}", "--exp", "{tmp}"], "not a front.csv"),
    (["--sim", "{run}", "--segment", "0.25"], "segment"),
    (["--sim", "{run}", "--exp", "{tmp}/nan.csv"], "not finite numbers"),
    (["--sim", "{run}", "--exp", "{tmp}/text.csv"], "not finite numbers"),
    (["--sim", "{run}", "--exp", "{tmp}/back.csv"], "receding"),
    (["--sim", "{run}", "--exp", "{tmp}/utf16.csv"], "not a readable CSV"),
])
def test_cli_bad_input_is_one_line(tmp_path, lumped, capsys, args, message):
    _, path = lumped
    rows = "\n".join(f"{k},{k * 0.002},{0.5 + k * 0.1}" for k in range(8))
    (tmp_path / "nan.csv").write_text("frame,t_s,x_mm\n" + rows + "\n8,0.016,nan\n")
    (tmp_path / "text.csv").write_text("frame,t_s,x_mm\n" + rows + "\n8,0.016,far\n")
    (tmp_path / "back.csv").write_text("frame,t_s,x_mm\n" + "\n".join(
        f"{k},{k * 0.002},{2.0 - k * 0.1}" for k in range(8)) + "\n")
    (tmp_path / "utf16.csv").write_bytes(("frame,t_s,x_mm\n" + rows).encode("utf-16"))
    out = tmp_path / "cmp"
    argv = ["compare", *[a.format(tmp=tmp_path, run=path) for a in args], "-o", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not out.exists()


def test_slice_run_leaves_the_experiments_in_their_real_channel(tmp_path, lumped):
    """sph-2d runs are analysed as the channel without side walls; experiments keep the run's w × b."""
    run, _ = lumped
    exact = pd.DataFrame({"t_s": run.t_s[::5], "x_mm": run.x_m[::5] * 1e3})  # a perfect recording
    exact.to_csv(tmp_path / "front.csv", index=False)
    comp = compare(write_run(tmp_path / "slice.h5", replace(run, generator="sph-2d")), [tmp_path / "front.csv"])
    pairs = comp.pairs.set_index("pair")
    assert pairs.loc["exp vs theory", "r_squared"] == pytest.approx(1.0, abs=1e-9)
    exp = comp.estimates.set_index("source").loc[f"exp {tmp_path.name}"]  # named after front.csv's folder
    assert exp["eta_mPa_s"] == pytest.approx(1.0, rel=1e-4)
    assert not comp.setup.side_walls and comp.setup.width == 1e-3
    assert comp.exp[tmp_path.name].setup.side_walls and comp.exp[tmp_path.name].setup.width == 1e-3


def test_theory_velocity_of_a_run_from_rest_starts_at_rest(tmp_path, lumped):
    """compare.png's v(x) theory is the velocity of the front panel's x(t): the quasi-steady
    front's for a lumped run, and for a run that carries inertia one that rises from rest."""
    from frontrheo.compare_report import theory_velocity
    from frontrheo.inertia import Inertia, integrate
    from frontrheo.theory import front_velocity

    run, path = lumped
    comp = compare(path)
    x, u = theory_velocity(comp, run.t_s)
    s = comp.setup
    inner = slice(5, -5)  # np.gradient is one-sided at the ends
    np.testing.assert_allclose(u[inner], front_velocity(x[inner], s.drive, 1e-3, 1.0, s.channel, s.tubes), rtol=1e-4)
    draft = replace(run, front_model="inertia")
    s = draft.setup()
    x_rest = integrate(run.t_s, s.drive, 1e-3, 1.0, s.channel, s.tubes, Inertia(998.0), 0.0, 0.0, 0.0)[0]
    comp = compare(write_run(tmp_path / "rest.h5", replace(draft, x_m=x_rest)))
    x, u = theory_velocity(comp, run.t_s)
    assert u[0] < 0.05 * u.max() and x[0] == pytest.approx(0.0, abs=1e-9)


def test_a_note_says_when_the_trace_reads_as_another_fluid_than_the_runs(tmp_path):
    """The fluid is chosen from the trace; where that is not the run's fluid, compare says so."""
    t = np.linspace(0.0, 0.05, 400)
    run = lumped_run(t, 300e-6, 1e-3, 500.0, (), {"model": "power-law", "K_Pa_sn": 0.1, "n": 0.6})
    for fluid, noted in (({"model": "power-law", "K_Pa_sn": 0.1, "n": 0.6}, False),
                         ({"model": "newtonian", "viscosity_Pa_s": 0.01}, True)):
        path = tmp_path / f"{noted}.h5"
        write_run(path, replace(run, fluid=fluid))
        notes = compare(path).notes
        assert any("reads as power-law" in n for n in notes) == noted


def _recorded(folder, run, setup, **summary):
    """An analyze-like results folder of ``run``'s exact front, recorded at ``setup``."""
    folder.mkdir()
    pd.DataFrame({"t_s": run.t_s[::5], "x_mm": run.x_m[::5] * 1e3}).to_csv(folder / "front.csv", index=False)
    (folder / "summary.json").write_text(json.dumps({"inputs": setup.describe(), **summary}))
    return folder


def test_an_experiment_is_analysed_at_its_recorded_setup_and_says_so(tmp_path, lumped):
    """A recording at 300 Pa without a tube, compared with a run at 500 Pa behind a tube: its η is
    the liquid's (read at 300 Pa it is 1 mPa·s; at the run's 500 Pa and tube it read ~1.7)."""
    _, path = lumped
    recorded = lumped_run(np.linspace(0.0, 0.15, 301), 150e-6, 1e-3, 300.0, (), WATER)
    exp = _recorded(tmp_path / "rec300", recorded, recorded.setup(),
                    inertia_modelled=True, fluid="newtonian", eta_Pa_s=0.998e-3)
    comp = compare(path, [exp])
    row = comp.estimates.set_index("source").loc["exp rec300"]
    assert row["setup"] == "recorded" and row["eta_mPa_s"] == pytest.approx(1.0, rel=1e-3)
    note = next(n for n in comp.notes if n.startswith("rec300: recorded with"))
    assert "ΔP 300 Pa (run: 500 Pa)" in note and "tubes none (run: 10 mm × 125 µm)" in note
    assert any("own analyze, with the liquid's inertia, read newtonian η = 0.9980 mPa·s" in n for n in comp.notes)
    assert "recorded" in format_comparison(comp)
    # the same recording without its summary.json: the run's setup, said so
    (exp / "summary.json").unlink()
    comp = compare(path, [exp])
    assert comp.estimates.set_index("source").loc["exp rec300", "setup"] == "run (no record)"
    assert any("rec300: no summary.json" in n and "run's setup" in n for n in comp.notes)


def test_an_experiment_recorded_at_the_runs_setup_has_no_setup_note(tmp_path, lumped):
    run, path = lumped
    comp = compare(path, [_recorded(tmp_path / "same", run, run.setup())])
    assert comp.estimates.set_index("source").loc["exp same", "setup"] == "run"
    assert not any("recorded with" in n for n in comp.notes)


def test_an_unreadable_summary_beside_an_experiment_is_an_error(tmp_path, lumped, capsys):
    run, path = lumped
    exp = _recorded(tmp_path / "bad", run, run.setup())
    (exp / "summary.json").write_text("{not json")
    assert main(["compare", "--sim", str(path), "--exp", str(exp), "-o", str(tmp_path / "c"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "summary.json: not a readable analyze summary" in err and "\n" not in err
    assert not (tmp_path / "c").exists()


def test_a_run_whose_rendered_video_is_gone_is_compared_without_it(tmp_path, lumped, capsys):
    run, _ = lumped
    path = write_run(tmp_path / "run.h5", replace(run, rendering=Rendering(FPS, "run.avi", 0.0, LOOK.inlet_offset)))
    out = tmp_path / "cmp"
    assert main(["compare", "--sim", str(path), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "sim vs theory" in printed and "sim video (image pipeline)" not in printed
    assert f"the rendered video run.h5 names ({tmp_path / 'run.avi'}) is not found" in printed
    estimates = pd.read_csv(out / "estimates.csv")
    assert list(estimates["source"]) == ["theory (run.h5 fluid)", "sim trace"]
    assert json.loads((out / "comparison.json").read_text())["tracker"] is None


def test_a_power_law_rows_eta_is_labelled_and_given_at_its_reference_shear_rate(tmp_path):
    """analyze states a power law's η at γ̇_ref; compare's table gives the same number under that
    name, beside the Newtonian fit's η_N, which a Newtonian row alone has."""
    from frontrheo.analysis import analyze_trace, trace_summary

    xanthan = {"model": "power-law", "K_Pa_sn": 0.1, "n": 0.6}
    run = lumped_run(np.linspace(0.0, 0.5, 401), 300e-6, 1e-3, 500.0, (Tube(0.01, 250e-6),), xanthan)
    comp = compare(write_run(tmp_path / "xanthan.h5", run))
    sim = comp.estimates.set_index("source").loc["sim trace"]
    own = trace_summary(analyze_trace(run.trace(), run.setup()))
    assert sim["eta_ref_mPa_s"] == pytest.approx(own["eta_ref_Pa_s"] * 1e3, rel=1e-9)
    assert sim["gamma_ref_1_s"] == pytest.approx(own["gamma_ref_1_s"], rel=1e-9)
    assert sim["eta_mPa_s"] == pytest.approx(own["eta_Pa_s"] * 1e3, rel=1e-9) != pytest.approx(sim["eta_ref_mPa_s"])
    table = format_comparison(comp)
    assert "η(γ̇_ref) mPa·s" in table and "η_N: the Newtonian fit's η" in table
    assert f"{sim['eta_ref_mPa_s']:.4f}" in table


def test_a_newtonian_row_has_no_reference_shear_rate(lumped):
    _, path = lumped
    comp = compare(path)
    sim = comp.estimates.set_index("source").loc["sim trace"]
    assert sim["fluid"] == "newtonian" and pd.isna(sim["eta_ref_mPa_s"]) and pd.isna(sim["gamma_ref_1_s"])
    assert "η(γ̇_ref)" not in format_comparison(comp)
