"""The uncertainty budget (docs/physics.md "Uncertainty budget")."""
import math

import numpy as np
import pytest

from frontrheo import water
from frontrheo.analysis import analyze_trace, analyze_video, summary, trace_summary
from frontrheo.config import Setup
from frontrheo.errors import SetupError
from frontrheo.kinematics import FrontTrace
from frontrheo.theory import Tube
from frontrheo.uncertainty import budget, budget_of, monte_carlo, video_of
from recordings import make_recording, moving_front

TRUTH = Setup(height=150e-6, width=1e-3, pressure=500.0, tubes=(Tube(0.01, 125e-6),), surface_tension=0.0728,
              contact_angle=math.radians(60.0))
#: standard uncertainties of a careful bench: the channel from a profilometer, a calibrated gauge
U = {"height": 2e-6, "width": 10e-6, "pressure": 5.0, "tube0_length": 0.2e-3, "tube0_radius": 2e-6,
     "surface_tension": 0.5e-3, "contact_angle": math.radians(3.0)}


def _trace(setup: Setup, eta=1e-3, noise=2e-6, seed=0, fps=500.0):
    t = np.arange(0.0, 0.2, 1 / fps)
    x = moving_front(t, setup, eta)
    keep = x < 6e-3
    rng = np.random.default_rng(seed)
    return FrontTrace(np.arange(keep.sum()), t[keep], x[keep] + rng.normal(0, noise, keep.sum()),
                      np.full(keep.sum(), noise))


def _stated(rng) -> Setup:
    """TRUTH with every input off by a random amount drawn from its standard uncertainty."""
    d = {k: rng.normal(0.0, u) for k, u in U.items()}
    return Setup(height=TRUTH.height + d["height"], width=TRUTH.width + d["width"],
                 pressure=TRUTH.pressure + d["pressure"],
                 tubes=(Tube(0.01 + d["tube0_length"], 125e-6 + d["tube0_radius"]),),
                 surface_tension=TRUTH.surface_tension + d["surface_tension"],
                 contact_angle=TRUTH.contact_angle + d["contact_angle"], tolerances=U, fluid="newtonian")


@pytest.mark.slow
def test_sensitivities_are_the_shares_of_the_drive():
    """η ∝ drive where the liquid's inertia is negligible (ρ = 1 kg/m³; the viscous end
    corrections, modelled, keep the proportion)."""
    light = Setup(**{**TRUTH.__dict__, "density": 1.0})
    rh = analyze_trace(_trace(light), light)
    b = budget(rh)
    terms = {t.key: t for t in b.terms}
    eta = b.estimates["eta"].value
    drive, p_c = TRUTH.drive, TRUTH.capillary_pressure
    assert terms["pressure"].sensitivity("eta", eta) == pytest.approx(500.0 / drive, rel=2e-3)  # η ∝ drive
    assert terms["surface_tension"].sensitivity("eta", eta) == pytest.approx(p_c / drive, rel=2e-3)
    theta = TRUTH.contact_angle  # d ln η/d ln θ = −(p_c/drive) θ tan θ
    assert terms["contact_angle"].sensitivity("eta", eta) == pytest.approx(-p_c / drive * theta * math.tan(theta),
                                                                           rel=5e-3)
    # no tolerance given: sensitivities only, and the entrance coefficients' own (the model's judgement)
    assert rh.checks["inertia_modelled"] and b.untoleranced
    assert b.estimates["eta"].systematic == pytest.approx(terms["entrance"].contribution["eta"], rel=1e-12)
    assert any("d ln η/d ln q" in line for line in b.lines())


@pytest.mark.slow
def test_temperature_moves_eta_by_the_fluids_coefficient():
    base = dict(height=150e-6, pressure=500.0, tubes=(Tube(0.01, 125e-6),), temperature=295.15,
                tolerances={"temperature": 0.5})
    rh = analyze_trace(_trace(Setup(**base)), Setup(**base))
    term = next(t for t in budget(rh).terms if t.key == "temperature")
    assert term.contribution["eta"] / rh.fits["newtonian"].params["eta"] == pytest.approx(
        0.5 * abs(water.viscosity_temperature_coefficient(295.15)), rel=1e-9)  # water's, −2.3 %/K at 22 °C
    rh = analyze_trace(_trace(Setup(**base)), Setup(**base, viscosity_tc=-0.05))
    term = next(t for t in budget(rh).terms if t.key == "temperature")
    assert term.sensitivity("eta", rh.fits["newtonian"].params["eta"]) == pytest.approx(-0.05)


@pytest.mark.slow
def test_linearised_budget_agrees_with_monte_carlo():
    rh = analyze_trace(_trace(TRUTH), Setup(**{**TRUTH.__dict__, "tolerances": U}))
    b = budget(rh)
    draws = monte_carlo(rh, samples=300, seed=1)
    for q in ("eta", "tau_w", "gamma_w"):
        assert np.std(draws[q], ddof=1) == pytest.approx(b.estimates[q].systematic, rel=0.12), q
    assert np.mean(draws["eta"]) == pytest.approx(b.estimates["eta"].value, rel=0.01)


@pytest.mark.slow
def test_the_95_percent_interval_covers_the_truth_of_perturbed_inputs():
    """The metrologist's test: the stated inputs off by random amounts drawn from their
    stated uncertainties; the truth (η = 1 mPa·s) inside η ± 2 u_c in at least 90 % of 60
    (98 % of 150 when measured with another seed: a budget that good fails it with a chance
    under 0.1 %)."""
    rng = np.random.default_rng(7)
    covered, stat_only = [], []
    for k in range(60):
        rh = analyze_trace(_trace(TRUTH, seed=k), _stated(rng))
        e = budget(rh).estimates["eta"]
        covered.append(abs(e.value - 1e-3) <= e.expanded)
        stat_only.append(abs(e.value - 1e-3) <= 2 * e.statistical)
    assert np.mean(covered) >= 0.9
    assert np.mean(stat_only) < 0.3  # the fit's standard error alone would not cover it


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    rec = make_recording(tmp_path_factory.mktemp("budget") / "w.avi", frames=90)
    setup = Setup(**{**rec.setup.__dict__, "fps": rec.fps, "tolerances": {"height": 2e-6}})
    return rec, analyze_video(rec.path, setup)


def _walled_background(line_px: int, inner=(100, 220), shape=(320, 640), seed=0):
    """A dry channel between two walls drawn in the wall's material, outside the channel (the
    channel's edge at the lines' inner flanks), or, for ``line_px`` 0, plain steps."""
    rng = np.random.default_rng(seed)
    img = np.full(shape, 150.0)
    y0, y1 = inner
    img[y0:y1] = 110.0
    if line_px:
        img[y0 - line_px:y0] = img[y1:y1 + line_px] = 230.0
    import cv2
    return np.clip(cv2.GaussianBlur(img, (0, 0), 0.8) + rng.normal(0, 2, shape), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("line_px", [0, 2, 4, 8])
def test_the_walls_width_uncertainty_covers_where_the_edge_lies_in_a_wall_line(line_px):
    from frontrheo.calibration import find_channel
    from frontrheo.uncertainty_inputs import wall_width_uncertainty

    bg = _walled_background(line_px)
    band = find_channel(bg)
    stat, edge = wall_width_uncertainty(bg, band)
    u = math.hypot(stat, edge)
    assert abs(band.width_px - 120.0) <= 2 * u  # the 95 % interval holds the inner flanks' distance
    if line_px == 0:
        assert u < 0.5  # a step leaves no doubt where the edge is
    else:
        assert u >= 0.5 * line_px  # the line's width is in it


@pytest.mark.slow
def test_the_scale_read_off_the_walls_carries_its_uncertainty(analysed):
    rec, a = analysed
    video = video_of(a)
    true_px = rec.look.channel_width * rec.look.px_per_m
    line = 0.5 * rec.look.wall_px  # each wall a line of this σ, centred on the wall
    assert video.scale_source == "channel walls" and 2 * line <= video.wall_width_u < 3 * line
    assert abs(video.wall_width_px - true_px) <= 2 * video.wall_width_u
    b = budget_of(a)
    term = next(t for t in b.terms if t.key == "wall_width_px")
    assert term.contribution["eta"] > 0 and term.sensitivity("eta", b.estimates["eta"].value) > 0.9
    e = b.estimates["eta"]
    assert abs(e.value - 1e-3) <= e.expanded  # the render's truth
    assert 0 < e.systematic and e.statistical < e.systematic


@pytest.mark.slow
def test_summary_carries_the_combined_uncertainties(analysed):
    _, a = analysed
    s = summary(a)
    assert s["eta_u_Pa_s"] >= s["eta_stderr_Pa_s"] and s["eta_U95_Pa_s"] == pytest.approx(2 * s["eta_u_Pa_s"])
    table = s["uncertainty_budget"]
    assert table["terms"][0]["contribution_eta_Pa_s"] == max(
        t["contribution_eta_Pa_s"] or 0.0 for t in table["terms"])  # largest first
    assert "fps" in table["inputs_without_tolerance"]
    assert "uncertainty_budget" in trace_summary(a.rheology)  # a trace alone: the setup's inputs


def test_the_viscosity_coefficients_tolerance_enters_through_the_temperatures_and_is_labelled_per_kelvin():
    """η is reported at the stated T, so d ln η/dT = c ± u(c) adds η u(T) u(c); summary.json names the
    temperature's sensitivity per K and the coefficient's in K, not d ln η/d ln q."""
    base = dict(height=150e-6, pressure=500.0, tubes=(Tube(0.01, 125e-6),), temperature=295.15,
                viscosity_tc=-0.02, tolerances={"temperature": 0.5, "viscosity_tc": 0.01}, front_model="quasi-steady",
                fluid="newtonian")
    rh = analyze_trace(_trace(Setup(**base)), Setup(**base))
    b = budget(rh)
    eta = b.estimates["eta"].value
    terms = {t.key: t for t in b.terms}
    assert terms["viscosity_tc"].contribution["eta"] == pytest.approx(eta * 0.5 * 0.01, rel=1e-12)
    assert terms["temperature"].contribution["eta"] == pytest.approx(eta * 0.5 * 0.02, rel=1e-12)
    assert b.estimates["eta"].systematic == pytest.approx(eta * 0.5 * math.hypot(0.02, 0.01), rel=1e-9)
    rows = {t["input"]: t for t in b.summary()["uncertainty_budget"]["terms"]}
    assert rows["temperature"]["dlneta_dT_1_K"] == pytest.approx(-0.02) and "dlneta_dlnq" not in rows["temperature"]
    assert rows["viscosity_tc"]["dlneta_dtc_K"] == pytest.approx(0.5)
    assert rows["height"]["dlneta_dlnq"] < 0  # the others keep their d ln η/d ln q
    assert any("fluid's d ln η/dT [%/K]" in line and "+0.5 K" in line for line in b.lines())


def test_a_viscosity_coefficient_tolerance_needs_a_temperature():
    with pytest.raises(SetupError, match="viscosity_tc: .*give the temperature"):
        Setup(height=150e-6, viscosity_tc=-0.02, tolerances={"viscosity_tc": 0.01})


def test_the_budget_table_shows_every_input_or_says_how_many_it_leaves_out():
    from frontrheo.uncertainty_table import Budget, Estimate, Term

    terms = [Term(f"tube{i}_length", 0.01, None, "given", {"eta": -1e-3 / (i + 1)}, {}) for i in range(14)]
    b = Budget({"eta": Estimate(1e-3, 1e-6, 0.0)}, terms, "eta", None)
    rows = b.lines()
    assert sum("tube " in r and "length L" in r for r in rows) == 14 and "tube 14 length L [mm]" in rows[-2]
    assert rows[-1] == "  no tolerance given for 14 input(s): they are not in u_c"
    short = b.lines(limit=8)
    assert sum("length L" in r for r in short) == 8
    assert "… 6 more input(s)" in short[-2] and "summary.json" in short[-2]


@pytest.mark.slow
def test_the_inlet_offsets_sensitivity_is_per_mm_and_is_that_of_a_refit_from_a_moved_inlet(water_avi):
    """An inlet offset is often 0, where d ln η/d ln q says nothing: its sensitivity is d ln η/dx
    per mm, the same as analysing the trace again with the inlet 0.05 mm further out."""
    from dataclasses import replace

    setup = replace(water_avi.setup, fps=water_avi.fps)
    a = analyze_video(water_avi.path, setup)
    row = next(t for t in budget_of(a).summary()["uncertainty_budget"]["terms"] if t["input"] == "inlet_offset")
    assert "dlneta_dlnq" not in row
    tr, delta = a.rheology.trace, 0.05e-3
    moved = FrontTrace(tr.frame, tr.t, tr.x + delta, tr.x_err)
    eta0 = a.rheology.fits["newtonian"].params["eta"]
    eta1 = analyze_trace(moved, replace(a.rheology.setup, inlet_offset=setup.edge_offset + delta)).fits["newtonian"].params["eta"]
    assert row["dlneta_dx_1_mm"] == pytest.approx(math.log(eta1 / eta0) / (delta * 1e3), rel=0.1)
