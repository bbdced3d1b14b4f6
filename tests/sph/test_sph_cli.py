"""`sph run`: one-line errors without output files; a short run writes the documented HDF5."""
import subprocess
import sys

import h5py
import numpy as np
import pytest

from sph.cli import main
from sph.output import read_diagnostics, read_snapshots

from sph_cases import CASES


def _sph(*args):
    return subprocess.run([sys.executable, "-m", "sph.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize("content, message", [
    (None, "case file not found"),
    ('scene = "droplet"\n', "missing key 'dimension'"),
    ((CASES / "droplet2d.toml").read_text().replace("viscosity", "viscosty"), "unknown key 'viscosty'"),
    ("scene = [", "not valid TOML"),
])
def test_bad_input_is_one_line_without_output(tmp_path, content, message):
    case = tmp_path / "case.toml"
    if content is not None:
        case.write_text(content)
    out = tmp_path / "run.h5"
    result = _sph("run", str(case), "-o", str(out), "--quiet")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert "Traceback" not in result.stderr
    assert not out.exists() and not list(tmp_path.glob("*.partial"))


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
