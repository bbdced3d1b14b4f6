"""A user's files are never deleted, renamed or written into by a results folder."""
import hashlib
import os
import shutil
from pathlib import Path

import pytest

from frontrheo.cli import main
from frontrheo.errors import SetupError
from frontrheo.results_folder import MARK, atomic_folder, check_target, safe_name
from recordings import make_recording


def _snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) with the sha256 of its bytes."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    """A folder holding a good recording and its sidecar, as a user keeps them."""
    folder = tmp_path_factory.mktemp("safety") / "rec"
    folder.mkdir()
    make_recording(folder / "good.avi", frames=70)
    (folder / "good.toml").write_text('height = "150um"\npressure = "500Pa"\ntube = ["1cm:125um"]\n'
                                      'inlet_offset = "0.5mm"\nfps = 500\nscale = "100px/mm"\n')
    return folder


def _refused(capsys, argv, words):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0], err


def test_output_on_the_folder_that_holds_the_input_is_refused(rec, capsys):
    before = _snapshot(rec.parent)
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(rec), "--quiet"], "holds the input")
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(rec.parent), "--quiet"], "holds the input")
    assert _snapshot(rec.parent) == before


def test_output_on_a_users_folder_or_file_is_refused(rec, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    paper = tmp_path / "paper.pdf"
    paper.write_bytes(b"%PDF-1.4 keep me")
    before = _snapshot(tmp_path)
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(mine), "--quiet"], "did not write")
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(paper), "--quiet"], "a file of that name")
    assert _snapshot(tmp_path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "paper.pdf"]  # no hidden leftovers


def test_output_on_a_symbolic_link_is_refused_as_such(rec, tmp_path, capsys):
    target = tmp_path / "empty"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(link), "--quiet"], "symbolic link")
    assert link.is_symlink() and not any(target.iterdir())


def test_output_on_the_working_folder_is_refused(rec, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data.csv").write_text("1,2\n")
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", ".", "--quiet"], "working folder")
    assert sorted(os.listdir(tmp_path)) == ["data.csv"]


@pytest.mark.slow
def test_own_results_are_replaced_but_not_with_a_users_file_in_them(rec, tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["analyze", str(rec / "good.avi"), "-o", str(out), "--quiet"]) == 0
    assert (out / MARK).is_file()
    assert main(["analyze", str(rec / "good.avi"), "-o", str(out), "--quiet"]) == 0  # a re-run replaces
    (out / "my_plot.png").write_bytes(b"mine")
    _refused(capsys, ["analyze", str(rec / "good.avi"), "-o", str(out), "--quiet"], "my_plot.png")
    assert (out / "my_plot.png").read_bytes() == b"mine"


@pytest.mark.slow
def test_an_empty_folder_is_used(rec, tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert main(["analyze", str(rec / "good.avi"), "-o", str(out), "--quiet"]) == 0
    assert (out / "summary.json").is_file()


def test_a_failed_write_leaves_the_earlier_results_and_no_temporary_folder(tmp_path):
    out = tmp_path / "res"
    with atomic_folder(out, "analyze") as tmp:
        (tmp / "a.csv").write_text("first")
    with pytest.raises(RuntimeError):
        with atomic_folder(out, "analyze") as tmp:
            (tmp / "a.csv").write_text("second")
            raise RuntimeError("disk full")
    assert (out / "a.csv").read_text() == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_results_of_another_kind_are_not_replaced(tmp_path):
    out = tmp_path / "res"
    with atomic_folder(out, "compare") as tmp:
        (tmp / "comparison.csv").write_text("x")
    with pytest.raises(SetupError, match="another kind"):
        check_target(out, "analyze")


@pytest.mark.parametrize("stem, name", [("..", "recording"), (".", "recording"), ("", "recording"),
                                        ("a/../b", "a_.._b"), (".hidden", "hidden"), ("x\x00y\n", "x_y_"),
                                        ("p500_1", "p500_1")])
def test_safe_names(stem, name):
    assert safe_name(stem) == name
    assert "/" not in safe_name(stem) and safe_name(stem) not in (".", "..")


@pytest.mark.slow
def test_batch_manifest_with_dot_stems_keeps_the_users_files(rec, tmp_path, capsys):
    """A row whose stem is '..' used to send the failure clean-up's rmtree to OUT itself."""
    shutil.copy(rec / "good.avi", tmp_path / "good.avi")
    manifest = tmp_path / "m.csv"
    manifest.write_text("video,height,pressure,fps,scale\n..,150um,500Pa,500,100px/mm\n"
                        "good.avi,150um,500Pa,500,100px/mm\n")
    out = tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1", "--quiet"]) == 1
    assert (out / "recordings" / "good" / "summary.json").is_file()
    (out / "recordings" / "mine.txt").write_text("keep")
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1", "--quiet"]) == 1
    assert (out / "recordings" / "mine.txt").read_text() == "keep"
    assert (out / "batch.csv").is_file() and (out / "recordings" / "good" / "summary.json").is_file()
    assert manifest.is_file() and (tmp_path / "good.avi").is_file()


def test_two_rows_that_become_one_name_are_refused(tmp_path, capsys):
    manifest = tmp_path / "m.csv"
    manifest.write_text("video,height\na b.avi,150um\na_b.avi,150um\n")
    _refused(capsys, ["batch", str(manifest), "-o", str(tmp_path / "out"), "--quiet"], "several recordings")


def test_batch_output_on_the_recordings_folder_is_refused(rec, capsys):
    before = _snapshot(rec)
    _refused(capsys, ["batch", str(rec), "-o", str(rec), "--jobs", "1", "--quiet"], "holds the input")
    assert _snapshot(rec) == before


def test_batch_output_on_a_users_folder_is_refused(rec, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("keep")
    _refused(capsys, ["batch", str(rec), "-o", str(mine), "--jobs", "1", "--quiet"], "did not write")
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]
