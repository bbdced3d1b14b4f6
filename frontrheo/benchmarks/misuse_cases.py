"""The catalogue of misuse of every command, as a careless or hostile user commits it.

:func:`make_assets` writes the recordings the cases start from; :func:`cases` builds the
catalogue over them: bad outputs (folders that hold inputs or a user's files), bad units and
numbers, impossible geometry, missing, empty, corrupt, truncated or mislabelled files,
damaged batch state, traces that cannot be a filling, resource exhaustion, and a few good
inputs that must give the right answer. :mod:`frontrheo.benchmarks.misuse` runs and judges
them.
"""
from __future__ import annotations

import contextlib
import io
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .real_footage import REAL_FOOTAGE


@dataclass(frozen=True)
class Case:
    """``argv`` of ``tool`` (frontrheo or sph) run in a folder that ``prepare`` fills;
    ``expect`` is "error" or "success"; ``check`` judges a success (True: right answer);
    ``out`` is the output the command must not leave behind on an error; ``own`` a folder of
    the tool's own results, which it may replace (a batch's output folder)."""

    name: str
    group: str
    tool: str
    argv: tuple[str, ...]
    prepare: Callable[[Path], None]
    expect: str = "error"
    check: Callable[[Path], bool] | None = None
    out: str | None = "out"
    quick: bool = False  # part of the fast share run by the tests
    own: str | None = None


# -- the recordings the cases start from ------------------------------------------------------

SIDECAR = ('height = "150um"\npressure = "500Pa"\ntube = ["1cm:125um"]\ninlet_offset = "0.5mm"\n'
           'fps = 500\nscale = "100px/mm"\n')


def make_assets(folder: Path) -> None:
    """A small good recording (``good.avi`` with its sidecar, η = 1 mPa·s), a TIFF stack
    of it, an image folder, a lumped run file, and a dark-liquid recording that recedes."""
    import numpy as np

    from ..config import build_setup
    from ..runfile import lumped_run, write_run
    from ..synthetic import Look, filling_trace, synthesize

    folder.mkdir(parents=True, exist_ok=True)
    look = Look(width_px=480, height_px=160, px_per_m=100e3, inlet_offset=0.5e-3, dust=10)
    setup = build_setup({"height": "150um", "pressure": "500Pa", "tube": ["1cm:125um"], "inlet_offset": "0.5mm"})
    t, x = filling_trace(setup, 1e-3, 1.0, 500.0, 90, 0.03)
    for name in ("good.avi", "stack.tif", "frames"):
        synthesize(folder / name, t, x, look, 500.0)
    synthesize(folder / "recede.avi", t, np.where(np.isnan(x), 6e-3, 6e-3 - np.nan_to_num(x) * 0.7), look, 500.0)
    (folder / "good.toml").write_text(SIDECAR)
    run = lumped_run(np.linspace(0.0, 0.15, 301), 150e-6, 1e-3, 500.0, setup.tubes,
                     {"model": "newtonian", "viscosity_Pa_s": 1e-3})
    write_run(folder / "run.h5", run)


def _copy(*names: str) -> Callable[[Path], None]:
    def prepare(d: Path) -> None:
        for n in names:
            src = ASSETS / n
            (shutil.copytree if src.is_dir() else shutil.copy)(src, d / n)
    return prepare


def _then(first: Callable[[Path], None], then: Callable[[Path], None]) -> Callable[[Path], None]:
    def prepare(d: Path) -> None:
        first(d)
        then(d)
    return prepare


def _write(name: str, data: bytes | str) -> Callable[[Path], None]:
    def prepare(d: Path) -> None:
        p = d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return prepare


def _eta_within(rel: float) -> Callable[[Path], bool]:
    def check(d: Path) -> bool:
        s = json.loads((d / "out" / "summary.json").read_text())
        return s.get("eta_Pa_s") is not None and abs(s["eta_Pa_s"] / 1e-3 - 1) <= rel
    return check


ASSETS = Path()  # set by :func:`cases`


def cases(assets: Path, quick_only: bool = False) -> list[Case]:
    """The catalogue, over the recordings :func:`make_assets` wrote into ``assets``."""
    global ASSETS
    ASSETS = assets
    out: list[Case] = []

    def add(name, group, argv, prepare=None, tool="frontrheo", quick=False, **kw):
        out.append(Case(name, group, tool, tuple(argv), prepare or _copy("good.avi", "good.toml"), quick=quick, **kw))

    for section in (_data_safety, _units, _files, _results, _batch_state, _run_files, _sph):
        section(add, assets)
    return [c for c in out if c.quick] if quick_only else out


def _data_safety(add, assets: Path) -> None:
    """Data safety: outputs that hold inputs or a user's files."""
    good = _copy("good.avi", "good.toml")
    A = ("analyze", "good.avi")
    rec = _then(_write("rec/good.avi", (assets / "good.avi").read_bytes()), _write("rec/good.toml", SIDECAR))
    add("-o the input's folder", "data loss", ["analyze", "rec/good.avi", "-o", "rec"], rec, quick=True, out=None)
    add("-o above the input", "data loss", ["analyze", "rec/good.avi", "-o", "."], rec, out=None)
    add("-o the working folder", "data loss", [*A, "-o", "."], out=None, quick=True)
    add("-o an existing file", "data loss", [*A, "-o", "paper.pdf"], _then(good, _write("paper.pdf", b"%PDF")),
        out=None, quick=True)
    add("-o a user's folder", "data loss", [*A, "-o", "mine"], _then(good, _write("mine/notes.txt", "keep")), out=None)
    add("-o results with a user's file", "data loss", [*A, "-o", "res"],
        _then(_then(good, _write("res/.frontrheo.json", '{"software": "frontrheo", "kind": "analyze", "files": []}')),
              _write("res/mine.png", b"x")), out=None)
    add("-o the input video itself", "data loss", [*A, "-o", "good.avi"], out=None)
    add("batch -o its own source", "data loss", ["batch", ".", "-o", ".", "--jobs", "1"], out=None)
    add("batch row '..'", "data loss", ["batch", "m.csv", "-o", "out", "--jobs", "1"],
        _then(good, _write("m.csv", "video,height\n..,150um\n")), expect="error-1", out=None, quick=True)
    add("batch rows '.' and '..'", "data loss", ["batch", "m.csv", "-o", "out", "--jobs", "1"],
        _then(good, _write("m.csv", "video,height\n.,150um\n..,150um\ngood.avi,150um\n")), expect="error-1",
        out=None)
    add("compare -o the run's folder", "data loss", ["compare", "--sim", "run.h5", "-o", "."], _copy("run.h5"),
        out=None)
    add("sph render over the case file", "data loss", ["render", "run.h5", "-o", "run.toml"],
        _then(_copy("run.h5"), _write("run.toml", "# my case\n")), tool="sph", out=None)
    add("sph run -o the case file", "data loss", ["run", "c.toml", "-o", "c.toml"],
        _write("c.toml", (Path(__file__).resolve().parents[2] / "sph/cases/droplet2d.toml").read_text()),
        tool="sph", out=None)


def _units(add, assets: Path) -> None:
    """Numbers and units."""
    A = ("analyze", "good.avi")
    units = {
        "--height": ["150,0um", "10**10**10um", "150", "150Pa", "-150um", "0um", "1e308um", "150 um um", "nan um",
                     "inf um", "150um±", "1,000um", "x" * 100, "150µm€", "(150)um", "150uM?"],
        "--pressure": ["500,0Pa", "1e300Pa", "-5Pa", "500", "500m", "5e5kPa"],
        "--fps": ["500,0", "1e20", "0", "-500", "1e-300", "fast", "500Pa", "inf"],
        "--scale": ["0px/mm", "1e-9px/mm", "120,5px/mm", "120", "120mm", "1e12px/mm"],
        "--surface-tension": ["72,8mN/m", "72mN", "-72mN/m", "7e9mN/m"],
        "--contact-angle": ["1000deg", "30", "-30deg", "30kg"],
        "--segment": ["1nm", "0mm", "-1mm", "1km", "1"],
        "--width": ["1,0mm", "0mm", "5km"],
        "--inlet-offset": ["2km", "0,5mm", "1e9m"],
        "--tube": ["5cm", "5cm:-1um", "5km:125um", ":", "5cm:125um:3mm", "5,0cm:125um"],
        "--roi": ["0,0,10", "a,b,c,d", "-5,0,100,100", "0,0,5000,5000"],
        "--inlet-at": ["left", "1e99", "-3"],
    }
    for flag, values in units.items():
        key = flag[2:].replace("-", "_")
        for v in values:
            extra = ["--surface-tension", "72mN/m"] if flag == "--contact-angle" else \
                ["--contact-angle", "30deg"] if flag == "--surface-tension" else []
            add(f"{flag} {v[:24]!r}", "units and ranges", [*A, flag, v, *extra],
                quick=v in ("150,0um", "10**10**10um", "1e20", "1000deg", "1nm", "0px/mm"))
            # the same value in a sidecar, and in a batch manifest's column
            pairs = {key: v, **({"surface_tension": "72mN/m"} if key == "contact_angle" else
                                {"contact_angle": "30deg"} if key == "surface_tension" else {})}
            body = "".join(f"{k} = {json.dumps([w] if k == 'tube' else w)}\n" for k, w in pairs.items())
            base = "" if key == "height" else 'height = "150um"\n'
            add(f"sidecar {key} = {v[:20]!r}", "units and ranges", ["analyze", "good.avi"],
                _then(_copy("good.avi"), _write("good.toml", base + body)))
            cols = {"video": "good.avi", **({} if key == "height" else {"height": "150um"}), **pairs}
            row = ",".join(f'"{w}"' for w in cols.values())
            add(f"manifest {key} = {v[:20]!r}", "units and ranges", ["batch", "m.csv", "--jobs", "1"],
                _then(_copy("good.avi"), _write("m.csv", ",".join(cols) + "\n" + row + "\n")), expect="error-1",
                out=None, own="results")
    add("batch --height 300 (no unit)", "units and ranges", ["batch", ".", "--height", "300", "--jobs", "1"],
        quick=True)


def _files(add, assets: Path) -> None:
    """Files."""
    good = _copy("good.avi", "good.toml")
    add("missing video", "files", ["analyze", "absent.avi", "--height", "150um"], quick=True)
    add("empty video", "files", ["analyze", "e.avi", "--height", "150um"], _write("e.avi", b""))
    add("text file as video", "files", ["analyze", "t.avi", "--height", "150um"], _write("t.avi", "not a video\n"))
    add("random bytes as video", "files", ["analyze", "r.avi", "--height", "150um"],
        _write("r.avi", bytes(range(256)) * 64), quick=True)
    add("PNG named .avi", "files", ["analyze", "p.avi", "--height", "150um"],
        _write("p.avi", b"\x89PNG\r\n\x1a\n" + bytes(200)))
    add("folder without images", "files", ["analyze", "empty", "--height", "150um"], _write("empty/readme.txt", "x"))
    add("truncated AVI", "files", ["analyze", "good.avi"],
        _then(good, lambda d: (d / "good.avi").write_bytes((d / "good.avi").read_bytes()[:200_000])),
        expect="success-or-error")
    add("truncated TIFF", "files", ["analyze", "stack.tif", "--height", "150um", "--pressure", "500Pa", "--tube",
                                    "1cm:125um", "--inlet-offset", "0.5mm", "--fps", "500", "--scale", "100px/mm"],
        _then(_copy("stack.tif"), lambda d: (d / "stack.tif").write_bytes((d / "stack.tif").read_bytes()[:-900_000])),
        expect="success-or-error")
    for label, data in [("binary", b"\x00\xff\x10" * 30), ("UTF-16", SIDECAR.encode("utf-16")),
                        ("NUL byte", b'height = "150um"\x00\n'), ("tube = 5", b'height = "150um"\ntube = 5\n'),
                        ("a table", b'[height]\nvalue = 1\n'), ("broken TOML", b"height = = 3\n"),
                        ("fps = 1e20", b'height = "150um"\nfps = 1e20\n'), ("height = true", b"height = true\n"),
                        ("unknown key", b'height = "150um"\ncolour = "red"\n')]:
        add(f"sidecar: {label}", "files", ["analyze", "good.avi"], _then(_copy("good.avi"), _write("good.toml", data)),
            quick=label in ("UTF-16", "tube = 5"))
    add("image names with duplicate numbers", "files", ["analyze", "frames", "--height", "150um", "--fps", "500"],
        _then(_copy("frames"), lambda d: shutil.copy(sorted((d / "frames").iterdir())[5], d / "frames" / "img_5.png")),
        quick=True)
    add("every second image missing", "files",
        ["analyze", "frames", "--height", "150um", "--pressure", "500Pa", "--tube", "1cm:125um", "--inlet-offset",
         "0.5mm", "--fps", "500", "--scale", "100px/mm", "-o", "out"],
        _then(_copy("frames"), lambda d: [p.unlink() for k, p in enumerate(sorted((d / "frames").iterdir())) if k % 2]),
        expect="success", check=_eta_within(0.01))


def _results(add, assets: Path) -> None:
    """Results that must be right or refused."""
    A = ("analyze", "good.avi")
    add("good recording", "results", [*A, "-o", "out"], expect="success", check=_eta_within(0.01), quick=True)
    add("a receding front", "results", ["analyze", "recede.avi", "--height", "150um", "--pressure", "500Pa",
                                        "--fps", "500", "--scale", "100px/mm"], _copy("recede.avi"), quick=True)
    add("no walls and no scale", "results", ["analyze", "real.mp4", "--height", "300um"],
        _write("real.mp4", REAL_FOOTAGE.read_bytes()))


def _batch_state(add, assets: Path) -> None:
    """Batch state."""
    good = _copy("good.avi", "good.toml")
    def _batch_then(damage):
        def prepare(d):
            good(d)
            (d / "bad.avi").write_bytes(bytes(range(256)) * 64)  # fails, and is remembered as failed
            from ..cli import main
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                main(["batch", str(d), "-o", str(d / "out"), "--jobs", "1", "--quiet"])
            damage(d)
        return prepare
    add("batch after summary.json deleted", "batch state", ["batch", ".", "-o", "out", "--jobs", "1"],
        _batch_then(lambda d: (d / "out/recordings/good/summary.json").unlink()), expect="error-1", out=None,
        own="out")
    add("batch with a corrupt failed.json", "batch state", ["batch", ".", "-o", "out", "--jobs", "1"],
        _batch_then(lambda d: (d / "out/recordings/bad.failed.json").write_bytes(b"\xff{{")), expect="error-1",
        out=None, own="out", quick=True)
    add("batch manifest in UTF-16", "batch state", ["batch", "m.csv", "--jobs", "1"],
        _then(good, _write("m.csv", "video,height\ngood.avi,150um\n".encode("utf-16"))))
    add("batch manifest without video column", "batch state", ["batch", "m.csv", "--jobs", "1"],
        _then(good, _write("m.csv", "clip,height\ngood.avi,150um\n")))
    add("batch --jobs 0", "batch state", ["batch", ".", "--jobs", "0"])


def _run_files(add, assets: Path) -> None:
    """Run files and experiments."""
    def _h5(change):
        def prepare(d):
            import h5py
            import numpy as np
            shutil.copy(ASSETS / "run.h5", d / "run.h5")
            with h5py.File(d / "run.h5", "a") as h5:
                change(h5, np)
        return prepare
    for label, change in [
        ("constant x", lambda h5, np: h5["trace/x_m"].__setitem__(..., 1e-3)),
        ("decreasing x", lambda h5, np: h5["trace/x_m"].__setitem__(..., h5["trace/x_m"][()][::-1].copy())),
        ("negative x", lambda h5, np: h5["trace/x_m"].__setitem__(..., h5["trace/x_m"][()] - 0.01)),
        ("zero viscosity", lambda h5, np: h5.attrs.__setitem__("fluid", '{"model": "newtonian", "viscosity_Pa_s": 0}')),
        ("negative viscosity", lambda h5, np: h5.attrs.__setitem__("fluid", '{"model": "newtonian", "viscosity_Pa_s": -1}')),
        ("1-D frames", lambda h5, np: (h5.create_dataset("video/frames", data=np.zeros(9, np.uint8)),
                                       h5.attrs.__setitem__("video_fps", 500.0))),
        ("missing fluid", lambda h5, np: h5.attrs.__delitem__("fluid")),
        ("text times", lambda h5, np: (h5.__delitem__("trace/t_s"), h5.__setitem__("trace/t_s", np.array([b"a"] * 301)))),
        ("height 1e308", lambda h5, np: h5.attrs.__setitem__("height_m", 1e308)),
    ]:
        add(f"run.h5: {label}", "run files", ["compare", "--sim", "run.h5"], _h5(change), quick=label == "constant x")
    add("run.h5 not HDF5", "run files", ["compare", "--sim", "run.h5"], _write("run.h5", b"junk" * 10))
    for label, rows in [("NaN", "0,0.0,0.5\n1,0.002,nan\n"), ("text", "0,0.0,0.5\n1,0.002,far\n"),
                        ("receding", "".join(f"{k},{k * 0.002},{2 - k * 0.1}\n" for k in range(8)))]:
        add(f"--exp front.csv with {label}", "run files", ["compare", "--sim", "run.h5", "--exp", "f.csv"],
            _then(_copy("run.h5"), _write("f.csv", "frame,t_s,x_mm\n" + "".join(
                f"{k},{k * 0.002},{0.5 + 0.1 * k}\n" for k in range(8)) * (label != "receding") + rows)),
            quick=label == "NaN")


def _sph(add, assets: Path) -> None:
    """Sph."""
    droplet = (Path(__file__).resolve().parents[2] / "sph/cases/droplet2d.toml").read_text()
    for label, text in [("dimension = 2.0", droplet.replace("dimension = 2", "dimension = 2.0")),
                        ("end_time = inf", droplet.replace("end_time = 3.0e-3", "end_time = inf")),
                        ("spacing = 1e-9", droplet.replace("spacing = 2.0e-5", "spacing = 1e-9")),
                        ("not TOML", "spacing = = 1\n"), ("binary", "\x00\x01\x02")]:
        add(f"sph case: {label}", "sph", ["run", "c.toml", "-o", "c.h5"], _write("c.toml", text), tool="sph",
            out="c.h5", quick=label == "spacing = 1e-9")
    for flag, v in [("--fps", "0"), ("--scale", "0px/mm"), ("--size", "5x5"), ("--size", "9999999x2"),
                    ("--fps", "1e9"), ("--inlet-offset", "-1m")]:
        add(f"sph render {flag} {v}", "sph", ["render", "run.h5", "-o", "r.avi", flag, v], _copy("run.h5"),
            tool="sph", out="r.avi")
    add("sph unknown flag", "sph", ["run", "--bogus"], _write("x", ""), tool="sph", out=None)
    add("frontrheo unknown flag", "files", ["analyze", "--bogus"], _write("x", ""), out=None)
    add("inspect a missing video", "files", ["inspect", "absent.avi", "-o", "out"], _write("x", ""), quick=True)
    add("inspect random bytes", "files", ["inspect", "r.avi", "-o", "out"], _write("r.avi", bytes(range(256)) * 64))
    add("inspect -o the input's folder", "data loss", ["inspect", "rec/good.avi", "-o", "rec"],
        _write("rec/good.avi", (assets / "good.avi").read_bytes()), out=None)
    add("inspect --roi beyond the frame", "units and ranges", ["inspect", "good.avi", "--roi", "0,0,5000,5000",
                                                               "-o", "out"])
