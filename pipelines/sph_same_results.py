"""Whether a change of sph's code left its results as they were: short variants of the shipped
cases (each channel model, with the end position, with the end time and a trace interval, and
the generic scenes), run by this checkout and by a base commit's, their run files compared bit
for bit.

    python pipelines/sph_same_results.py BASE [--out DIR] [--cases NAME ...]

BASE is a commit (checked out detached under DIR for the run, removed after) or the path of a
checkout. Both run the same case files (this checkout's cases, shortened, written to DIR).
Every dataset and every snapshot's and frame's attribute must be equal (NaN equal to NaN); the
root attributes that differ are listed (the wall time left out), as a change of wording may
change some. Exit status 1 where a dataset differs. Runs of Taichi on the CPU are deterministic:
the same checkout twice gives equal files. Each case takes a few seconds.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "sph" / "cases"
#: root attributes that differ between any two runs
VOLATILE = {"wall_time_s"}
SHORT_CHANNEL = {"spacing": "30um", "channel": {"length": "1mm", "tube": ["6cm:250um"]}}
#: name: (shipped case, its keys replaced; a table's keys replaced within it, None: removed)
VARIANTS = {
    "water2d": ("channel/water_300um.toml", {**SHORT_CHANNEL, "end_position": "0.5mm"}),
    "water2d_time": ("channel/water_300um.toml", {
        **SHORT_CHANNEL, "end_position": None, "end_time": "3ms",
        "output": {"trace_interval": "20us", "front": "volume", "snapshot_interval": "1ms"}}),
    "powerlaw2d": ("channel/powerlaw_300um.toml", {"spacing": "37.5um", "end_position": "1.35mm"}),
    "water3d": ("channel/water_300um_3d.toml", {
        "spacing": "75um", "end_position": "0.3mm",
        "channel": {"length": "1.5mm", "width": "600um", "tube": ["6cm:250um"]}}),
    "lumped": ("channel/water_300um.toml", {"model": "lumped"}),
    "lumped_powerlaw": ("channel/powerlaw_300um.toml", {"model": "lumped"}),
    "droplet2d": ("droplet2d.toml", {"end_time": 2e-4, "spacing": 4e-5,
                                     "output": {"snapshot_interval": 5e-5, "diagnostics_interval": 1e-5}}),
    "droplet2d_every_step": ("droplet2d.toml", {"end_time": 1e-4, "spacing": 4e-5,
                                                "output": {"snapshot_interval": 3e-5, "diagnostics_interval": 0.0}}),
    "droplet3d": ("droplet3d.toml", {"end_time": 5e-5, "spacing": 4e-5,
                                     "output": {"snapshot_interval": 2e-5, "diagnostics_interval": 1e-5}}),
    "hydrostatic2d": ("hydrostatic2d.toml", {"end_time": 2e-3, "spacing": 5e-5,
                                             "output": {"snapshot_interval": 5e-4, "diagnostics_interval": 1e-4}}),
    "poiseuille2d": ("poiseuille2d.toml", {"end_time": 0.02, "spacing": 5e-5,
                                           "output": {"snapshot_interval": 0.005, "diagnostics_interval": 0.002}}),
}


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def short_case(shipped: str, changes: dict) -> str:
    """The TOML of the shipped case with ``changes`` made (tables of one level, as case files have)."""
    data = tomllib.loads((CASES / shipped).read_text())
    for key, value in changes.items():
        if isinstance(value, dict):
            data.setdefault(key, {}).update(value)
        elif value is None:
            data.pop(key, None)
        else:
            data[key] = value
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(v)}" for kk, v in table.items()]
    return "\n".join(lines) + "\n"


def _equal(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")


def compare_runs(path_a, path_b) -> tuple[int, list[str], list[str]]:
    """Datasets compared, what differs among the datasets and their groups' attributes, and the
    root attributes that differ (:data:`VOLATILE` aside), of two run files."""
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        members_a, members_b = {}, {}
        fa.visititems(members_a.__setitem__)
        fb.visititems(members_b.__setitem__)
        bad = [f"only in one: {name}" for name in sorted(set(members_a) ^ set(members_b))]
        datasets = 0
        for name in sorted(set(members_a) & set(members_b)):
            a, b = members_a[name], members_b[name]
            if isinstance(a, h5py.Dataset):
                datasets += 1
                if not _equal(a[()], b[()]):
                    bad.append(name)
            bad += [f"{name}@{k}" for k in sorted(set(a.attrs) | set(b.attrs))
                    if k not in a.attrs or k not in b.attrs or not _equal(a.attrs[k], b.attrs[k])]
        roots = [k for k in sorted(set(fa.attrs) | set(fb.attrs)) if k not in VOLATILE and
                 (k not in fa.attrs or k not in fb.attrs or not _equal(fa.attrs[k], fb.attrs[k]))]
    return datasets, bad, roots


def _run(tree: Path, case: Path, out: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(case), "-o", str(out), "--quiet"],
                       cwd=tree, env=env, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"{tree}: sph run {case.name} failed: {r.stderr.strip()[-500:]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", help="a commit, or the path of a checkout")
    ap.add_argument("--out", type=Path, default=None, help="where the cases and run files go (default: a temporary folder)")
    ap.add_argument("--cases", nargs="+", choices=sorted(VARIANTS), default=list(VARIANTS))
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="sph-same-"))
    out.mkdir(parents=True, exist_ok=True)
    base, worktree = Path(args.base), None
    if not base.is_dir():
        worktree = base = out / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), args.base], check=True,
                       capture_output=True)
    different = False
    try:
        for name in args.cases:
            case = out / f"{name}.toml"
            case.write_text(short_case(*VARIANTS[name]))
            runs = {side: out / f"{name}.{side}.h5" for side in ("base", "this")}
            for side, tree in (("base", base), ("this", ROOT)):
                runs[side].unlink(missing_ok=True)
                _run(tree, case, runs[side])
            datasets, bad, roots = compare_runs(runs["base"], runs["this"])
            different |= bool(bad)
            print(f"{name:22s} {datasets:4d} datasets: {'equal' if not bad else 'DIFFER: ' + ', '.join(bad[:5])}; "
                  f"root attributes differing: {', '.join(roots) or 'none'}", flush=True)
    finally:
        if worktree is not None:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)], check=True)
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main())
