"""`sph run`: one-line errors without output files (frontrheo's rules: exit 2 for what a user
can cause, 1 for a solver stop, 3 for a bug); a short run writes the documented HDF5."""
import subprocess
import sys

import h5py
import numpy as np
import pytest

from sph.cli import main
from sph.output import RunWriter, read_diagnostics, read_snapshots

from sph_cases import CASES

DROPLET = (CASES / "droplet2d.toml").read_text()
LUMPED = (CASES / "channel" / "water_300um.toml").read_text().replace('model = "sph2d"', 'model = "lumped"')


def _sph(*args):
    return subprocess.run([sys.executable, "-m", "sph.cli", *map(str, args)], capture_output=True, text=True)


def _one_line(result, message, status=2):
    assert result.returncode == status, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("content, message", [
    (None, "case file not found"),
    ('scene = "droplet"\n', "missing key 'dimension'"),
    (DROPLET.replace("viscosity", "viscosty"), "unknown key 'viscosty'"),
    ("scene = [", "not valid TOML"),
    (DROPLET.replace("dimension = 2", "dimension = 2.0"), "'dimension' must be 2 or 3, got 2.0"),
    (DROPLET.replace("end_time = 3.0e-3", "end_time = inf"), "end_time = inf s is outside the range"),
    (DROPLET.replace("viscosity = 1.0e-2", "viscosity = nan"), "'viscosity' must be finite"),
    (DROPLET.replace("spacing = 2.0e-5", "spacing = 1e-9"), "up to 2.56e+12 particles, needing"),
])
def test_bad_input_is_one_line_without_output(tmp_path, content, message):
    case = tmp_path / "case.toml"
    if content is not None:
        case.write_text(content)
    out = tmp_path / "run.h5"
    result = _sph("run", case, "-o", out, "--quiet")
    _one_line(result, message)
    assert not out.exists() and not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize("args, message", [
    ([], "the following arguments are required: command"),
    (["run"], "the following arguments are required: case, -o/--output"),
    (["run", "c.toml", "-o", "r.h5", "--arch", "tpu"], "invalid choice: 'tpu'"),
    (["render", "run.h5"], "the following arguments are required: -o/--output"),
    (["fly"], "invalid choice: 'fly'"),
])
def test_usage_errors_are_one_line(args, message):
    _one_line(_sph(*args), message)


@pytest.mark.slow
def test_an_output_that_is_not_ours_is_refused(tmp_path):
    case = tmp_path / "lumped.toml"
    case.write_text(LUMPED)
    (tmp_path / "folder.h5").mkdir()
    mine = tmp_path / "mine.h5"
    mine.write_text("my notes")
    for out, message in [(tmp_path / "folder.h5", "is a folder"), (case, "a run file's name ends in .h5"),
                         (mine, "is not a run file written by sph"),
                         (tmp_path / "nowhere" / "run.h5", "does not exist")]:
        _one_line(_sph("run", case, "-o", out, "--quiet"), message)
    assert case.read_text() == LUMPED and mine.read_text() == "my notes"
    assert not list((tmp_path / "folder.h5").iterdir())
    out = tmp_path / "run.h5"
    assert main(["run", str(case), "-o", str(out), "--quiet"]) == 0
    assert main(["run", str(case), "-o", str(out), "--quiet"]) == 0  # its own run file is replaced
    disguised = tmp_path / "case.h5"
    disguised.write_text(LUMPED)
    _one_line(_sph("run", disguised, "-o", disguised, "--quiet"), "is the case file itself")


@pytest.mark.slow
def test_a_case_that_drives_no_flow_is_refused(tmp_path, capsys):
    case = tmp_path / "still.toml"
    case.write_text((CASES / "poiseuille2d.toml").read_text().replace("body_force = 1.0e-4", "body_force = 0.0")
                    .replace("spacing = 2.5e-5", "spacing = 1e-4"))
    assert main(["run", str(case), "-o", str(tmp_path / "run.h5"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and "c0 resolved from the case is 0 m/s" in err[-1]
    assert not list(tmp_path.glob("*.h5*"))


@pytest.mark.slow
def test_a_run_of_too_many_steps_is_refused_with_the_estimate(tmp_path, capsys):
    case = tmp_path / "long.toml"
    case.write_text(DROPLET.replace("end_time = 3.0e-3", "end_time = 1000.0")
                    .replace("snapshot_interval = 5.0e-4", "snapshot_interval = 1.0"))
    assert main(["run", str(case), "-o", str(tmp_path / "run.h5"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("error: ") and "time steps (Δt ≤ cfl h/c0 = " in err and "more than the 1e+08" in err
    assert not list(tmp_path.glob("*.h5*"))


def test_a_channel_run_of_too_many_steps_is_refused_before_it_starts(tmp_path, capsys):
    """The shipped water case to 1000 s instead of 4 mm: 5.2e8 acoustic steps (days of wall
    time) are refused with the estimate, before any particle is made."""
    case = tmp_path / "long.toml"
    case.write_text((CASES / "channel" / "water_300um.toml").read_text()
                    .replace('end_position = "4mm"', 'end_time = "1000s"'))
    assert main(["run", str(case), "-o", str(tmp_path / "run.h5"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("error: ") and "at least 5.18e+08 time steps" in err and "more than the 1e+08" in err
    assert not list(tmp_path.glob("*.h5*"))


def test_an_unexpected_error_is_one_line_exit_3_and_debug_shows_it(tmp_path, monkeypatch, capsys):
    import sph.case

    def broken(path):
        raise RuntimeError("boom")

    monkeypatch.setattr(sph.case, "load_case", broken)
    args = ["run", str(tmp_path / "c.toml"), "-o", str(tmp_path / "r.h5"), "--quiet"]
    assert main(args) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: unexpected RuntimeError: boom (rerun with --debug for the traceback)"]
    with pytest.raises(RuntimeError, match="boom"):
        main(args + ["--debug"])


def test_a_solver_stop_keeps_its_status_in_one_line(tmp_path, monkeypatch, capsys):
    import sph.channel.simulation
    from sph.errors import SolverError

    def leak(case, output, **kw):
        raise SolverError("at t = 0.001 s (step 12): particle 3 leaked through a wall")

    monkeypatch.setattr(sph.channel.simulation, "run_channel", leak)
    case = tmp_path / "water.toml"
    case.write_text((CASES / "channel" / "water_300um.toml").read_text())
    assert main(["run", str(case), "-o", str(tmp_path / "r.h5"), "--quiet"]) == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "error: at t = 0.001 s (step 12): particle 3 leaked through a wall"]


@pytest.mark.parametrize("stage", ["run", "flush", "interrupt"])
def test_run_writer_leaves_no_partial_file(tmp_path, monkeypatch, stage):
    from sph.particles import ParticleType, lattice, make_particles

    particles = make_particles(lattice([0, 0], [1e-3, 1e-3], 1e-4), ParticleType.FLUID, 1e-5)
    out = tmp_path / "run.h5"
    def full_disk(self):
        raise OSError(28, "No space left on device")

    if stage == "flush":  # writing the run's end fails
        monkeypatch.setattr(RunWriter, "_flush", full_disk)
    error = KeyboardInterrupt if stage == "interrupt" else OSError
    with pytest.raises(error):
        with RunWriter(out, {"scene": "test"}, "", particles) as w:
            w.add_row({"time_s": 0.0})
            if stage != "flush":
                raise error()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_short_run_writes_the_documented_file(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text((CASES / "poiseuille2d.toml").read_text()
                    .replace("spacing = 2.5e-5", "spacing = 1e-4")
                    .replace("end_time = 1.0", "end_time = 0.02"))
    out = tmp_path / "run.h5"
    assert main(["run", str(case), "-o", str(out), "--quiet"]) == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["completed"] and f.attrs["scene"] == "poiseuille"
        assert f.attrs["spacing_m"] == 1e-4 and "case_toml" in f.attrs
        assert f["snapshots/000000/x_m"].dtype == np.float32
        assert f["snapshots/000000/x_m"].compression == "gzip"
    d = read_diagnostics(out)
    for name in ("time_s", "dt_s", "kinetic_energy_J", "density_error_mean", "density_error_max",
                 "pressure_mean_Pa", "pressure_max_Pa"):
        assert name in d and np.all(np.isfinite(d[name]))
    assert d["time_s"][-1] >= 0.02 and np.all(np.diff(d["time_s"]) > 0)
    snaps = read_snapshots(out)
    assert [s["time_s"] for s in snaps][0] == 0.0 and snaps[-1]["time_s"] >= 0.0
    assert snaps[0]["x_m"].shape == (snaps[0]["kind"].size, 2)


@pytest.mark.slow
def test_a_quiet_run_prints_nothing_and_a_plain_one_keeps_stdout_empty(tmp_path):
    """Taichi's banner (printed at its import and by ti.init) is not on stdout, and --quiet
    silences stderr too."""
    case = tmp_path / "case.toml"
    case.write_text((CASES / "poiseuille2d.toml").read_text()
                    .replace("spacing = 2.5e-5", "spacing = 1e-4")
                    .replace("end_time = 1.0", "end_time = 0.002"))
    quiet = _sph("run", case, "-o", tmp_path / "q.h5", "--quiet")
    assert quiet.returncode == 0 and quiet.stdout == "" and quiet.stderr == "", quiet.stderr
    plain = _sph("run", case, "-o", tmp_path / "p.h5")
    assert plain.returncode == 0 and plain.stdout == "" and "Taichi" in plain.stderr
