"""frontrheo batch: replicate statistics, failures, skipping current work, Dask scheduler."""
import json
import shutil

import numpy as np
import pandas as pd
import pytest

from frontrheo.batch import find_jobs, input_hash
from frontrheo.cli import main
from frontrheo.config import build_setup
from frontrheo.groups import mean_front, segment_stats
from frontrheo.synthetic_batch import CONDITIONS, ETA_TRUE, write_replicates
from frontrheo.inertia import Inertia, lumped, slow_velocity
from frontrheo.inertia_check import density_of


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Three replicates of two conditions (water, 150 µm, 300 and 500 Pa) and a corrupt file."""
    folder = tmp_path_factory.mktemp("recordings")
    write_replicates(folder)
    (folder / "corrupt.avi").write_bytes(b"RIFF" + bytes(range(256)) * 8)
    shutil.copy(folder / "p300_1.toml", folder / "corrupt.toml")
    return folder


@pytest.fixture(scope="module")
def first_run(recordings, tmp_path_factory):
    """The default run (local Dask cluster on all cores)."""
    out = tmp_path_factory.mktemp("batch") / "out"
    status = main(["batch", str(recordings), "-o", str(out), "--quiet"])
    return out, status


def _read(out):
    return pd.read_csv(out / "batch.csv", keep_default_na=False).set_index("recording")


@pytest.mark.slow
def test_every_recording_is_listed_and_the_corrupt_one_failed(first_run):
    out, status = first_run
    assert status == 1  # not all succeeded
    table = _read(out)
    assert len(table) == 7
    assert table.loc["corrupt", "status"] == "failed"
    assert "not a video OpenCV can decode" in table.loc["corrupt", "reason"]
    ok = table.drop("corrupt")
    assert (ok["status"] == "ok").all() and (ok["reason"] == "").all()
    for name in ok.index:
        assert {p.name for p in (out / "recordings" / name).iterdir()} == {
            "front.csv", "segments.csv", "summary.json", "report.png", "input.sha256", ".frontrheo.json"}
    assert not (out / "recordings" / "corrupt").exists()


@pytest.mark.slow
def test_group_statistics_hold_the_truth(first_run):
    out, _ = first_run
    groups = pd.read_csv(out / "groups.csv").set_index("group")
    assert set(groups.index) == {"150um_300Pa", "150um_500Pa"}
    assert (groups["n_replicates"] == 3).all()
    assert groups.loc["150um_300Pa", "n_failed"] == 1 and groups.loc["150um_500Pa", "n_failed"] == 0
    assert (groups["fluid"] == "newtonian").all()
    np.testing.assert_allclose(groups["eta_mPa_s"], ETA_TRUE * 1e3, rtol=0.01)
    assert (groups["eta_std_mPa_s"] < 0.005).all()
    per_recording = _read(out).drop("corrupt")
    for group, part in per_recording.groupby("group"):
        assert groups.loc[group, "eta_mPa_s"] == pytest.approx(part["eta_mPa_s"].astype(float).mean(), rel=1e-5)
        assert groups.loc[group, "eta_std_mPa_s"] == pytest.approx(part["eta_mPa_s"].astype(float).std(), abs=1e-5)  # batch.csv: 6 digits
    segs = pd.read_csv(out / "group_segments.csv")
    for group, keys in (("150um_300Pa", CONDITIONS["p300"]), ("150um_500Pa", CONDITIONS["p500"])):
        setup = build_setup(keys)
        part = segs[(segs["group"] == group) & (segs["n_replicates"] == 3)]
        assert len(part) >= 4
        # segment mean velocity = the velocity at the midpoint (docs/physics.md), that of the
        # renders' front with inertia, on its slow manifold long after its start from rest
        coef = lumped(1.0, setup.channel, setup.tubes, Inertia(density_of(setup)[0]))
        v_true = np.array([slow_velocity(x, setup.drive, ETA_TRUE, 1.0, coef, density_of(setup)[0])
                           for x in part["x_mid_mm"] * 1e-3])
        np.testing.assert_allclose(part["v_mm_s"], v_true * 1e3, rtol=0.01)
        assert (part["v_std_mm_s"] < 0.01 * part["v_mm_s"]).all()
    fronts = pd.read_csv(out / "group_fronts.csv")
    assert {"group", "t_s", "x_mm", "x_std_mm", "n_replicates"} <= set(fronts.columns)
    assert fronts["x_std_mm"].max() < 0.02  # ≤ 2 px at 100 px/mm
    doc = json.loads((out / "groups.json").read_text())
    assert {g["group"] for g in doc["groups"]} == set(groups.index)
    assert (out / "batch_report.png").stat().st_size > 10_000


@pytest.mark.slow
def test_second_run_does_no_work(first_run, recordings, capsys):
    out, _ = first_run
    before = {p: p.stat().st_mtime_ns for p in (out / "recordings").rglob("*")}
    assert main(["batch", str(recordings), "-o", str(out), "--jobs", "1"]) == 1
    printed = capsys.readouterr().out
    table = _read(out)
    assert (table.drop("corrupt")["status"] == "current").all()
    assert table.loc["corrupt", "status"] == "failed" and "not a video" in table.loc["corrupt", "reason"]
    assert (table["seconds"].astype(float) == 0).all()
    assert {p: p.stat().st_mtime_ns for p in (out / "recordings").rglob("*")} == before
    assert "6 current, 1 failed" in printed


@pytest.mark.slow
def test_interrupted_batch_resumes(first_run, recordings, tmp_path):
    """Also the in-process path (--jobs 1) giving the parallel run's numbers."""
    out = tmp_path / "out"
    shutil.copytree(first_run[0], out)
    (out / "recordings" / "p500_2" / "input.sha256").unlink()  # killed before its completion mark
    (out / "recordings" / ".p500_3.new-k2x_9q").mkdir()  # a temporary folder of an interrupted write
    (out / "recordings" / ".notes").write_text("mine")  # the user's own hidden file stays
    assert main(["batch", str(recordings), "-o", str(out), "--jobs", "1", "--quiet"]) == 1
    table = _read(out)
    assert table.loc["p500_2", "status"] == "ok"
    assert (table.drop(["p500_2", "corrupt"])["status"] == "current").all()
    assert [p.name for p in (out / "recordings").glob(".*")] == [".notes"]
    pd.testing.assert_frame_equal(pd.read_csv(out / "groups.csv"), pd.read_csv(first_run[0] / "groups.csv"))


@pytest.mark.slow
def test_dask_scheduler_gives_the_same_numbers_as_the_local_path(first_run, recordings, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        assert main(["batch", str(recordings), "-o", str(tmp_path / "dask"), "--quiet",
                     "--scheduler", cluster.scheduler_address]) == 1
    assert (_read(tmp_path / "dask").drop("corrupt")["status"] == "ok").all()
    for name in ("groups.csv", "group_segments.csv", "group_fronts.csv"):  # first run: own LocalCluster
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "dask" / name), pd.read_csv(first_run[0] / name))


@pytest.mark.slow
def test_manifest_groups_and_per_row_setup(recordings, tmp_path):
    manifest = tmp_path / "manifest.csv"
    rows = ["video,group,height,pressure,tube,fps,inlet_offset,segment"]
    for k in (1, 2):  # no sidecar needed: copy the videos away from theirs
        shutil.copy(recordings / f"p500_{k}.avi", tmp_path / f"m{k}.avi")
        rows.append(f"m{k}.avi,water 500Pa,150um,500Pa,1cm:125um,400,0.3mm,0.5mm")
    manifest.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--quiet", "--jobs", "1"]) == 0
    groups = pd.read_csv(out / "groups.csv")
    assert list(groups["group"]) == ["water 500Pa"] and groups["n_replicates"].iloc[0] == 2
    jobs = find_jobs(manifest, {"pressure": "400Pa"})  # flags win over the row
    assert [j.setup.pressure for j in jobs] == [400.0, 400.0]


def test_input_hash_follows_video_and_setup(recordings):
    video = recordings / "p300_1.avi"
    setup = build_setup(CONDITIONS["p300"])
    other = build_setup({**CONDITIONS["p300"], "segment": "1mm"})
    assert input_hash(video, setup) == input_hash(video, build_setup(CONDITIONS["p300"]))
    assert input_hash(video, setup) != input_hash(video, other)
    assert input_hash(video, setup) != input_hash(recordings / "p300_2.avi", setup)


@pytest.mark.parametrize("content, message", [
    ("video,colour\na.avi,red\n", "unknown manifest column(s) colour"),
    ("path,group\na.avi,x\n", "manifest needs a 'video' column"),
])
def test_bad_manifest_is_one_line_error(tmp_path, capsys, content, message):
    manifest = tmp_path / "m.csv"
    manifest.write_text(content)
    assert main(["batch", str(manifest), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_mean_front_aligns_replicates_by_hand():
    t = np.arange(0.0, 0.1, 0.01)
    a = pd.DataFrame({"t_s": t, "x_mm": 1.0 + 10.0 * t})
    b = pd.DataFrame({"t_s": t + 0.05, "x_mm": 1.0 + 12.0 * t})  # starts later, faster
    front, x_ref = mean_front([a, b])
    assert x_ref == 1.0 and front["t_s"].iloc[0] == 0.0
    np.testing.assert_allclose(front["x_mm"], 1.0 + 11.0 * front["t_s"], atol=1e-12)
    np.testing.assert_allclose(front["x_std_mm"], np.sqrt(2.0) * front["t_s"], atol=1e-12)


def test_segment_stats_by_hand():
    s1 = pd.DataFrame({"x_mid_mm": [1.5, 2.5], "v_mm_s": [10.0, 9.0], "eta_mPa_s": [1.0, 1.1]})
    s2 = pd.DataFrame({"x_mid_mm": [1.5], "v_mm_s": [12.0], "eta_mPa_s": [0.9]})
    stats = segment_stats([s1, s2]).set_index("x_mid_mm")
    assert stats.loc[1.5, "n_replicates"] == 2 and stats.loc[2.5, "n_replicates"] == 1
    assert stats.loc[1.5, "v_mm_s"] == 11.0 and stats.loc[1.5, "v_std_mm_s"] == pytest.approx(np.sqrt(2.0))
    assert np.isnan(stats.loc[2.5, "eta_std_mPa_s"])


def test_output_folder_inside_the_source_is_not_a_recording(recordings, tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    shutil.copy(recordings / "p300_1.avi", source)
    (source / "results").mkdir()
    (source / "results" / "batch_report.png").write_bytes(b"png")
    names = [j.name for j in find_jobs(source, {"height": "150um"}, exclude=source / "results")]
    assert names == ["p300_1"]


def test_replicates_that_do_not_overlap_give_no_mean_front():
    a = pd.DataFrame({"t_s": [0.0, 0.1, 0.2], "x_mm": [1.0, 2.0, 3.0]})
    b = pd.DataFrame({"t_s": [0.0, 0.1, 0.2], "x_mm": [4.0, 5.0, 6.0]})
    front, x_ref = mean_front([a, b])
    assert x_ref == 4.0 and len(front) == 0 and list(front.columns) == ["t_s", "x_mm", "x_std_mm", "n_replicates"]


def test_missing_manifest_video_is_a_failed_recording(tmp_path):
    manifest = tmp_path / "m.csv"
    manifest.write_text("video,height\nabsent.avi,150um\n")
    (job,) = find_jobs(manifest, {})
    assert job.setup is None and job.error == f"no such file or folder: {tmp_path / 'absent.avi'}"


@pytest.mark.slow
def test_a_manifest_group_across_pressures_is_fitted_as_a_pressure_series(recordings, tmp_path):
    """One manifest group of water at 300 and 500 Pa: shared η and p_c (the renders have none)."""
    manifest = tmp_path / "series.csv"
    rows = ["video,group"]
    for name in ("p300_1", "p300_2", "p500_1", "p500_2"):
        shutil.copy(recordings / f"{name}.avi", tmp_path / f"{name}.avi")
        shutil.copy(recordings / f"{name}.toml", tmp_path / f"{name}.toml")
        rows.append(f"{name}.avi,water 150um")
    manifest.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--quiet", "--jobs", "1"]) == 0
    series = json.loads((out / "group_fits.json").read_text())["pressure_series"]
    fit = series["water 150um"]["fit"]
    assert fit["failed"] is None and fit["pressures_Pa"] == [300.0, 300.0, 500.0, 500.0]
    assert fit["eta_Pa_s"] == pytest.approx(ETA_TRUE, rel=0.01)
    assert abs(fit["p_c_Pa"]) < 3 * fit["p_c_u_Pa"] + 5.0 and fit["p_c_u_Pa"] > 0


def test_a_crash_in_one_pressure_series_is_recorded_and_the_others_fitted(tmp_path, monkeypatch):
    """A group whose fit raises anything (here the front ODE's OverflowError) is reported as not fitted."""
    import frontrheo.group_fit as group_fit
    from frontrheo.batch import Job
    from frontrheo.batch_groups import pressure_series

    rows, jobs = [], []
    for group in ("bad", "good"):
        for p in (300, 500):
            name = f"{group}{p}"
            folder = tmp_path / name
            folder.mkdir()
            pd.DataFrame({"frame": [0, 1, 2], "t_s": [0.0, 0.01, 0.02], "x_mm": [1.0, 1.5, 2.0],
                          "x_err_mm": [0.001] * 3}).to_csv(folder / "front.csv", index=False)
            (folder / "summary.json").write_text(json.dumps({"inputs": {"inlet_offset_mm": 0.5}, "inlet": {}}))
            rows.append({"recording": name, "group": group, "status": "ok", "result": name, "fluid": "newtonian"})
            jobs.append(Job(tmp_path / f"{name}.avi", name, group, build_setup({"height": "150um", "pressure": f"{p}Pa"})))

    def fit(recordings, *args, **kwargs):  # the first group's fit crashes
        if not fit.calls:
            fit.calls.append(1)
            raise OverflowError(34, "Numerical result out of range")
        return type("Fit", (), {"summary": lambda self: {"failed": None}})()
    fit.calls = []
    monkeypatch.setattr(group_fit, "fit_pressure_series", fit)
    series = pressure_series(pd.DataFrame(rows), jobs, tmp_path)
    assert series["bad"] == {"recordings": ["bad300", "bad500"],
                             "error": "unexpected OverflowError: (34, 'Numerical result out of range')"}
    assert series["good"]["fit"] == {"failed": None}
