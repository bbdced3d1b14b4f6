"""Synthetic round trips through the tracker, and each tracking failure mode."""
import numpy as np
import pandas as pd
import pytest

from recordings import SMALL, WATER_150, make_recording, tracking_error
from frontrheo.analysis import analyze_video
from frontrheo.calibration import find_channel
from frontrheo.errors import TrackingError
from frontrheo.config import Setup
from frontrheo.synthetic import render_frames, synthesize
from frontrheo.tracking import TrackerSettings, track_front
from frontrheo.video import open_frames

from dataclasses import replace


def track(path, **settings):
    return track_front(open_frames(path), TrackerSettings(**settings))


def test_mjpg_round_trip_sub_pixel(water_avi):
    r = track(water_avi.path)
    rms, bias = tracking_error(water_avi.truth, r.frame, r.x_px)
    assert rms < 0.5
    assert r.direction == "left-to-right"
    assert "left the view" in r.end_reason
    assert np.all(r.x_err_px > 0)


def test_viscosity_within_one_percent(water_avi):
    setup = replace(water_avi.setup, fps=water_avi.fps, scale=SMALL.px_per_m)
    a = analyze_video(water_avi.path, setup)
    assert a.rheology.fluid == "newtonian"
    assert a.rheology.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.01)
    assert np.all(np.abs(a.rheology.segments["eta_mPa_s"] - 1.0) < 0.02)


def test_scale_from_channel_walls(water_avi):
    band = find_channel(next(iter(open_frames(water_avi.path))))
    assert band.found
    assert band.width_px / (SMALL.px_per_m * 1e-3) == pytest.approx(1.0, abs=0.006)


@pytest.mark.parametrize("angle", [0.0, 1.0, -2.0, 5.0, -5.0])
def test_channel_tilt_is_measured_and_does_not_inflate_the_width(angle):
    import cv2
    frame = next(render_frames([2e-3], SMALL.with_(width_px=640, height_px=200)))
    rot = cv2.warpAffine(frame, cv2.getRotationMatrix2D((320, 100), angle, 1.0), (640, 200),
                         borderMode=cv2.BORDER_REFLECT)
    band = find_channel(rot)
    assert band.tilt_deg == pytest.approx(-angle, abs=0.1)  # image rows grow downwards
    assert band.width_px == pytest.approx(100.0, rel=0.01 * (1 + abs(angle)))  # rotation blurs the walls


def test_right_to_left_is_detected(tmp_path):
    rec = make_recording(tmp_path / "rtl.avi", look=SMALL.with_(direction="right-to-left"))
    r = track(rec.path)
    assert r.direction == "right-to-left"
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5


@pytest.mark.slow
def test_pinned_front_is_not_absorbed(tmp_path):
    """The front stops for 60 frames: the frozen model keeps seeing it where it is."""
    fps, n = 500.0, 150
    t = np.arange(n) / fps
    x = np.where(t < 0.03, np.nan, 0.5e-3 + 20e-3 * np.clip(t - 0.03, 0, None))
    pin = (t > 0.1) & (t < 0.22)
    x[pin] = x[np.flatnonzero(pin)[0]]
    x[t >= 0.22] = x[np.flatnonzero(pin)[0]] + 20e-3 * (t[t >= 0.22] - 0.22)
    rec = make_recording(tmp_path / "pinned.avi", x=x, frames=n, fps=fps)
    r = track(rec.path)
    pinned = np.isin(r.frame, np.flatnonzero(pin))
    assert pinned.sum() == pin.sum()  # tracked through the whole pause
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5
    assert r.frame.max() > np.flatnonzero(pin)[-1] + 20  # and after it


@pytest.mark.slow
def test_slow_front(tmp_path):
    """0.05 px per frame: far slower than MOG2's history would tolerate while learning."""
    fps, n = 100.0, 260
    t = np.arange(n) / fps
    x = np.where(t < 0.1, np.nan, 1.2e-3 + 0.05e-3 * (t - 0.1))  # 0.05 px/frame at 100 px/mm
    x[(t >= 0.1) & (t < 0.12)] = np.nan
    x = np.where(np.isnan(x) & (t >= 0.1), 1.2e-3, x)
    rec = make_recording(tmp_path / "slow.avi", x=x, frames=n, fps=fps)
    r = track(rec.path)
    assert len(r.frame) > 200
    rms, bias = tracking_error(rec.truth, r.frame, r.x_px, skip=5)
    assert rms < 0.5


def test_late_entry_and_warm_up_give_no_bogus_front(tmp_path):
    rec = make_recording(tmp_path / "late.avi", t_enter=0.1, frames=130)
    r = track(rec.path)
    first_visible = int(rec.truth["x_px"].first_valid_index())
    assert r.frame.min() >= max(first_visible, TrackerSettings().warmup)
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5


@pytest.mark.parametrize("change", [dict(drifting_dust=25, dust_speed_px=6.0), dict(flicker=0.06),
                                    dict(noise=8.0), dict(jitter_px=0.2)])
@pytest.mark.slow
def test_robust_to_nuisances(tmp_path, change):
    rec = make_recording(tmp_path / "nuisance.avi", look=SMALL.with_(**change))
    r = track(rec.path)
    rms, _ = tracking_error(rec.truth, r.frame, r.x_px)
    assert rms < 0.5 + 1.5 * change.get("jitter_px", 0.0)
    assert "left the view" in r.end_reason


@pytest.mark.parametrize("suffix", [".tif", ""])
def test_tiff_stack_and_image_folder(tmp_path, suffix):
    rec = make_recording(tmp_path / f"stack{suffix}", frames=60)
    r = track(rec.path)
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5


def test_no_front_in_view(tmp_path):
    rec = make_recording(tmp_path / "dry.avi", x=np.full(40, np.nan), frames=40)
    with pytest.raises(TrackingError, match="no front"):
        track(rec.path)


def test_front_that_never_moves(tmp_path):
    x = np.where(np.arange(60) < 20, np.nan, 2e-3)
    rec = make_recording(tmp_path / "still.avi", x=x, frames=60)
    with pytest.raises(TrackingError, match="never moves"):
        track(rec.path)


def test_refinement_beats_coarse_mask(water_avi):
    """Sub-pixel refinement cuts the frame-to-frame scatter (the meniscus rim leaves a
    constant forward offset of about 0.35 px, see docs/validation.md)."""
    def scatter(r):
        rms, bias = tracking_error(water_avi.truth, r.frame, r.x_px)
        return np.sqrt(rms**2 - bias**2)

    assert scatter(track(water_avi.path)) < 0.25 * scatter(track(water_avi.path, refine=False))


def test_renderer_tip_is_ground_truth():
    """Sanity of the synthetic ground truth: a noise-free frame's wet pixels end at x."""
    look = SMALL.with_(noise=0, blur_px=0, meniscus_rim=0, dust=0, vignetting=0, inlet_offset=0.0)
    frame = next(render_frames([1.234e-3], look))
    row = frame[look.height_px // 2].astype(float)
    cover = (look.dry - row) / (look.dry - look.liquid)
    assert np.clip(cover, 0, 1).sum() == pytest.approx(1.234e-3 * look.px_per_m, abs=0.02)


@pytest.mark.slow
def test_liquid_brighter_than_dry_channel(tmp_path):
    rec = make_recording(tmp_path / "bright.avi", look=SMALL.with_(liquid=240.0, meniscus_rim=0.0))
    r = track(rec.path, liquid="brighter")
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5
    with pytest.raises(TrackingError, match="recedes.*--liquid brighter"):  # not a filling of a dark liquid
        track(rec.path)


def test_opposite_meniscus_rim_gives_a_constant_offset(tmp_path):
    """Known limitation (docs/usage/analyze.md): a dark rim on a bright liquid pulls the edge back by about
    the rim's width — a constant offset, so the scatter stays sub-pixel and v is unbiased."""
    rec = make_recording(tmp_path / "rim.avi", look=SMALL.with_(liquid=240.0, meniscus_rim=30.0))
    r = track(rec.path, liquid="brighter")
    rms, bias = tracking_error(rec.truth, r.frame, r.x_px)
    assert np.sqrt(rms**2 - bias**2) < 0.15
    assert -3.0 < bias < 0.0


@pytest.mark.parametrize("specks", [0.0, 0.0003, 0.05])  # 2, ~10 and ~750 components
def test_components_are_opencvs(specks):
    """The blob search's own statistics of a few components, and OpenCV's of many: both
    OpenCV's connectedComponentsWithStats (labels, boxes, areas)."""
    import cv2

    from frontrheo.coarse_front import components

    rng = np.random.default_rng(7)
    mask = np.zeros((76, 400), np.uint8)
    mask[5:70, :180] = 255  # a liquid blob, a dust speck joined to it, a bubble apart
    mask[30:34, 180:186] = 255
    mask[40:50, 300:320] = 255
    mask[rng.random(mask.shape) < specks] = 255
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    n2, labels2, stats2 = components(mask)
    assert n2 == n and np.array_equal(labels2, labels)
    assert np.array_equal(stats2[1:], stats[1:])


def test_front_crosses_opaque_stripes_across_the_channel():
    """Bright electrodes across the channel, 6 px wide, that the liquid does not change:
    the front is tracked past each of them, not held at the first one."""
    n, look = 90, SMALL.with_(dust=0)
    x = np.where(np.arange(n) < 12, np.nan, look.inlet_offset + (np.arange(n) - 12) * 6e-3 / n)
    rng = np.random.default_rng(3)
    stripes = np.zeros(look.width_px, bool)
    for u in range(60, look.width_px, 100):
        stripes[u:u + 6] = True
    frames = []
    for f in render_frames(x, look):
        f[:, stripes] = np.clip(240 + rng.normal(0, look.noise, (f.shape[0], stripes.sum())), 0, 255)
        frames.append(f)
    r = track_front(frames, TrackerSettings())
    truth = (x - look.inlet_offset) * look.px_per_m
    err = r.x_px - truth[r.frame]
    assert r.x_px.max() > 400 and "left the view" in r.end_reason
    behind_stripe = np.zeros(r.frame.size, bool)  # liquid under a stripe cannot be seen
    for u in range(60, look.width_px, 100):
        behind_stripe |= (truth[r.frame] > u - 1) & (truth[r.frame] < u + 6 + 2 * TrackerSettings().edge_reach_px)
    assert np.sqrt(np.mean(err[~behind_stripe] ** 2)) < 0.5
    assert np.abs(err[behind_stripe]).max() < 7  # held at most at the stripe's near side


def test_lines_along_the_channel_that_the_liquid_covers_on_both_sides_are_not_its_walls(tmp_path):
    """Two opaque electrodes along the channel, at a third and two thirds of its width and of
    more contrast than its walls: the liquid fills the lanes on both sides of each, so the
    scale is read off the channel's walls, not off the electrodes (40 % of the width apart),
    and the front is tracked as without them."""
    from frontrheo.synthetic import write_video

    fps, n, look = 500.0, 60, SMALL.with_(dust=0)
    t = np.arange(n) / fps
    x = look.inlet_offset + 0.3e-3 + 12e-3 * t
    walls = find_channel(next(render_frames([np.nan], look)))
    lines = [int(walls.top + k * (walls.bottom - walls.top) / 3) for k in (1, 2)]
    rng = np.random.default_rng(4)
    frames = []
    for f in render_frames(x, look):
        for r in lines:
            f[r - 2:r + 2] = np.clip(10 + rng.normal(0, look.noise, (4, f.shape[1])), 0, 255)
        frames.append(f)
    write_video(tmp_path / "electrodes.avi", frames, fps, look)
    a = analyze_video(tmp_path / "electrodes.avi", Setup(height=150e-6, width=1e-3, pressure=500.0, fps=fps))
    assert a.scale_source == "channel walls" and a.px_per_m == pytest.approx(look.px_per_m, rel=0.01)
    assert any("not taken for its walls" in note for note in a.rheology.notes)
    truth_px = (x - look.inlet_offset) * look.px_per_m
    assert tracking_error(pd.DataFrame({"frame": np.arange(n), "x_px": truth_px}), a.track.frame, a.track.x_px)[0] < 0.5


def test_a_front_moving_through_the_warm_up_of_a_wall_less_view_is_tracked(tmp_path):
    """No walls, and the front crosses a third of the view during the warm-up: its trail in
    the warm-up's mean must neither read as walls nor hide the liquid from the tracker."""
    from frontrheo.config import build_setup
    from frontrheo.synthetic import write_video

    n, look = 70, SMALL.with_(walls=False, dust=0, inlet_offset=0.0)
    x = np.sqrt((0.2e-3) ** 2 + 2.5e-7 * np.arange(n))  # px: 20, 159 at frame 10, 416 at 69
    write_video(tmp_path / "fast.avi", render_frames(x, look), 50.0, look)
    a = analyze_video(tmp_path / "fast.avi", build_setup({"height": "150um", "pressure": "500Pa",
                                                           "scale": "100px/mm"}))
    assert not a.track.band.found and a.direction == "left-to-right"
    truth = x * look.px_per_m
    assert len(a.track.frame) >= n - TrackerSettings().warmup - 5
    assert np.median(np.abs(a.track.x_px - truth[a.track.frame])) < 0.5


def test_a_refusal_names_the_axis_and_direction_of_the_recording(tmp_path):
    """A vertical channel is tracked turned a quarter (its upward flow as left-to-right): a
    refusal still says what the recording shows, its walls' columns and the flow up."""
    from frontrheo.config import build_setup
    from frontrheo.synthetic import write_video

    look = SMALL.with_(direction="up", width_px=160, height_px=480)
    x = np.where(np.arange(40) < 20, np.nan, 2e-3)  # enters, then never moves
    write_video(tmp_path / "still_up.avi", render_frames(x, look), 100.0, look)
    with pytest.raises(TrackingError, match=r"walls found \(band columns .*\), vertical axis, direction up;"):
        analyze_video(tmp_path / "still_up.avi", build_setup({"height": "150um", "direction": "up"}))


def test_a_trace_that_falls_far_behind_its_furthest_point_is_refused_its_noise_is_not():
    from frontrheo.track_result import filling_positions

    band, s = find_channel(np.full((60, 400), 100, np.uint8)), TrackerSettings()
    rng = np.random.default_rng(1)
    slow = list(20 + np.linspace(0, 30, 300) + rng.normal(0, 0.35, 300))  # steps back half the time, by ≤ 1.5 px
    assert filling_positions(slow, s, band, "left-to-right", 400, 0, 300)[-1] == slow[-1]
    zigzag = list(np.r_[np.linspace(20, 60, 20), np.linspace(60, 30, 20), np.linspace(30, 70, 20)])
    with pytest.raises(TrackingError, match="30.0 px behind the furthest it had reached"):
        filling_positions(zigzag, s, band, "left-to-right", 400, 0, 60)


def test_a_chip_of_several_channels_is_said_to_hold_them(tmp_path):
    """Three channels in view and no --roi: the survey names their bands and asks for --roi
    (what analyze warns of, and puts before a refusal); a single channel's view names none."""
    from frontrheo.survey import survey
    from frontrheo.synthetic import Look

    chip = Look(width_px=640, height_px=480, px_per_m=100e3, neighbours=(0.6, 1.4), pitch=1.3e-3, dust=0)
    make_recording(tmp_path / "chip.avi", look=chip, frames=20)
    s = survey(open_frames(tmp_path / "chip.avi"), TrackerSettings().warmup)
    centres = sorted([(s.band.rows.start + s.band.rows.stop) / 2] + [(a + b) / 2 for a, b in s.other_channels])
    assert np.allclose(centres, 240 + np.array([-130, 0, 130]), atol=3)  # 1.3 mm apart at 100 px/mm
    assert "several channels in view" in s.several_channels() and "--roi" in s.several_channels()
    make_recording(tmp_path / "one.avi", look=chip.with_(neighbours=()), frames=20)
    assert survey(open_frames(tmp_path / "one.avi"), TrackerSettings().warmup).several_channels() is None


def test_the_warm_up_background_leaves_out_a_moving_front_and_keeps_the_walls():
    from frontrheo.warmup import dry_mean, wetted

    rng = np.random.default_rng(2)
    dry = np.full((60, 200), 150.0, np.float32)
    dry[20:24], dry[40:44] = 230.0, 230.0  # walls, which the liquid between them does not change
    frames = []
    for k in range(10):
        f = dry.copy()
        f[24:40, :20 + 15 * k] -= 40.0  # the front moves 15 px a frame between the walls
        frames.append(f + rng.normal(0, 3, f.shape).astype(np.float32))
    wet = wetted([-(f - frames[0]) for f in frames])
    assert not wet[-1][:22].any() and not wet[-1][42:].any()  # the walls and outside: dry throughout
    assert wet[-1][22:24].mean() < 0.3 and wet[-1][40:42].mean() < 0.3  # but for noise, beside the liquid
    assert wet[-1][26:38, 25:150].all() and not wet[-1][:, 170:].any()
    bg = dry_mean(frames, wet)
    assert np.abs(bg[:, 20:] - dry[:, 20:]).max() < 12 and abs(float(np.mean(bg[24:40, 20:150] - 150))) < 0.5


@pytest.mark.parametrize("port_px", [0.0, 150.0])
def test_a_front_already_in_the_channel_at_the_start_does_not_move_the_inlet(tmp_path, port_px):
    """x is measured from where the walls begin (a port in view), or from the image's edge where
    they run from it, whatever was wet in the first frame: here the front is 0.4 mm in."""
    fps, n = 500.0, 60
    t = np.arange(n) / fps
    x = 0.4e-3 + 15e-3 * t  # m from the inlet, already in the channel at frame 0
    look = SMALL.with_(inlet_offset=-port_px / SMALL.px_per_m)
    truth = synthesize(tmp_path / "in.avi", t, x, look, fps)
    setup = Setup(height=150e-6, width=1e-3, pressure=500.0, fps=fps, scale=SMALL.px_per_m)
    a = analyze_video(tmp_path / "in.avi", setup)
    source = a.track.inlet_source
    assert source == ("walls begin" if port_px else "image edge")
    trace = a.rheology.trace
    frames = np.asarray(trace.frame)
    err_px = (np.asarray(trace.x) - truth.set_index("frame").loc[frames, "x_mm"].to_numpy() * 1e-3) * SMALL.px_per_m
    assert abs(np.median(err_px)) < 1.0  # x from the inlet, not from the first frame's front


def test_where_the_walls_begin_is_found_to_a_pixel_and_an_electrode_across_them_is_not_their_end():
    rng = np.random.default_rng(3)
    img = np.full((240, 640), 150.0)
    img[80:160] = 110.0  # the channel
    img[76:80] = img[160:164] = 230.0  # its walls, lines drawn in the wall's material
    img[40:200, :120] = 70.0  # a port, wet from the start, where the walls are not
    img[:, 400:406] = 240.0  # an electrode across the chip
    band = find_channel(np.clip(img + rng.normal(0, 3, img.shape), 0, 255).astype(np.uint8))
    assert band.found and abs(band.start - 119.5) <= 1.0 and band.stop == 639.0


def test_a_tilted_front_without_walls_is_read_without_the_tilts_lead(tmp_path):
    """A strip tilted by 4° with no walls to level it by: the front's linear lead across the view
    (tilt × half the height, 8 px here) is not read as its position (η was 3.1 % low, no tube)."""
    setup = replace(WATER_150, tubes=(), pressure=300.0)
    rec = make_recording(tmp_path / "strip.avi", setup=setup, frames=80,
                         look=SMALL.with_(walls=False, tilt_deg=4.0, height_px=240))
    a = analyze_video(rec.path, replace(setup, fps=rec.fps, scale=SMALL.px_per_m))
    assert a.rheology.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.01)


@pytest.mark.parametrize("offset", [0.3e-3, 0.0, None])
def test_a_given_inlet_offset_holds_without_walls_though_the_front_is_in_view_at_the_start(tmp_path, offset):
    """No walls and the liquid already 0.2 mm into the view: the inlet the user places 0.3 mm
    beyond the frame's edge, or at it (an offset of 0 given), is used, not the first frame's wet edge;
    with none given, that edge is the inlet, and a warning says what it assumes and how to say otherwise."""
    from frontrheo.inlet_position import WET_EDGE

    fps, n = 500.0, 60
    t = np.arange(n) / fps
    x = (offset or 0.0) + 0.2e-3 + 15e-3 * t
    look = SMALL.with_(inlet_offset=offset or 0.0, walls=False)
    truth = synthesize(tmp_path / "strip.avi", t, x, look, fps)
    setup = Setup(height=150e-6, width=1e-3, pressure=500.0, fps=fps, scale=SMALL.px_per_m, inlet_offset=offset)
    a = analyze_video(tmp_path / "strip.avi", setup)
    warned = [n for n in a.rheology.notes if n.startswith("warning: without walls, x = 0 is taken where the region wet")]
    if offset is None:
        assert a.track.inlet_source == WET_EDGE and warned and "--inlet-offset 0mm" in warned[0]
        return
    assert a.track.inlet_source == "image edge" and not warned
    trace = a.rheology.trace
    err_px = (np.asarray(trace.x) - truth.set_index("frame").loc[np.asarray(trace.frame), "x_mm"].to_numpy() * 1e-3)
    assert abs(np.median(err_px) * SMALL.px_per_m) < 1.0


def test_a_liquid_of_the_other_sign_than_given_is_named_in_a_refusal(tmp_path, monkeypatch):
    """A brighter liquid analysed as the default darker one: the survey sees a brighter region grow
    far more than any darker one, and a refusal that does not already say so names --liquid
    brighter (a port in view had given only "the front never moves far enough"); a darker liquid,
    or the brighter one given as such, gets no such word."""
    import frontrheo.analysis as analysis
    from frontrheo.survey import survey

    bright = make_recording(tmp_path / "bright.avi", look=SMALL.with_(liquid=235.0), frames=40)
    dark = make_recording(tmp_path / "dark.avi", frames=40)
    warmup = TrackerSettings().warmup
    assert "pass --liquid brighter" in survey(open_frames(bright.path), warmup).sign_hint("darker")
    assert survey(open_frames(bright.path), warmup, liquid="brighter").sign_hint("brighter") is None
    assert survey(open_frames(dark.path), warmup).sign_hint("darker") is None

    def stalls(*args, **kwargs):
        raise TrackingError("the front never moves far enough: the best candidate moved 2.1 px")

    monkeypatch.setattr(analysis, "track_front", stalls)
    with pytest.raises(TrackingError, match=r"^a region brighter than the dry channel grows .* pass --liquid "
                                            r"brighter; what was seen there: the front never moves far enough"):
        analyze_video(bright.path, replace(bright.setup, fps=bright.fps))


def test_a_front_entering_during_the_warm_up_is_tracked_from_its_first_frames(tmp_path):
    """The front enters at the second frame: the warm-up frames are tracked once they have taught
    the dry channel, not lost (the trace began at frame 10)."""
    rec = make_recording(tmp_path / "early.avi", setup=replace(WATER_150, inlet_offset=0.0), t_enter=0.002, frames=40)
    r = track(rec.path)
    assert r.frame[0] < TrackerSettings().warmup // 2
    assert tracking_error(rec.truth, r.frame, r.x_px)[0] < 0.5
    assert len(r.kymograph) == 40  # one row per frame read, from frame 0
