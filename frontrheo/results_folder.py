"""Where results go, and the rules that keep a user's own files safe.

The tool replaces only a results folder that it wrote itself. Every such folder holds a
mark, :data:`MARK` (a small JSON file naming the software, the kind of result and the
files written). Before a folder is replaced the mark is checked, and so is every file in
the folder: a folder that holds anything the tool did not write — a recording, a note, a
sidecar — is refused with one line, and so is an existing plain file, a folder that holds
(or lies above) an input, and the working folder itself. Every delete happens inside a
temporary folder the tool made beside its own output.

:func:`atomic_folder` writes a results folder atomically; :func:`atomic_file` writes one
file atomically; :func:`safe_name` turns a recording's stem into a folder name that cannot
climb out of its parent.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterable

from . import __version__
from .errors import SetupError

#: the file that marks a folder as frontrheo's own results
MARK = ".frontrheo.json"


def write_mark(folder: Path, kind: str, files: Iterable[str] | None = None) -> None:
    """Mark ``folder`` as a ``kind`` results folder whose own files are ``files`` (by
    default, those in it now)."""
    names = sorted(p.name for p in folder.iterdir() if p.name != MARK) if files is None else sorted(files)
    data = {"software": "frontrheo", "version": __version__, "kind": kind, "files": names}
    (folder / MARK).write_text(json.dumps(data, indent=1) + "\n")


def read_mark(folder: Path) -> dict | None:
    """The mark of ``folder``, or None when it has none (or an unreadable one)."""
    try:
        data = json.loads((folder / MARK).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("software") == "frontrheo" else None


def check_target(out: Path, kind: str, inputs: Iterable[Path] = (), extra_ok: Iterable[str] = ()) -> Path:
    """Resolve ``out`` and refuse it unless the tool may write its ``kind`` results there.

    Allowed: a path that does not exist yet, an empty folder, or a folder marked as
    ``kind`` results that holds only the files its mark lists (and ``extra_ok`` names,
    e.g. a batch's own sub-folders). Refused with a :class:`SetupError`: a plain file,
    the working folder or one above it, a folder that holds or lies above an input, and
    any other folder.
    """
    target = Path(os.path.abspath(out))
    label = str(out)
    for inp in inputs:
        inp = Path(os.path.abspath(inp))
        if inp == target or target in inp.parents:
            raise SetupError(f"-o {label}: it holds the input {inp.name}; choose another output folder")
    cwd = Path.cwd()
    if target == cwd or target in cwd.parents:
        raise SetupError(f"-o {label}: that is the working folder (or above it); choose a new folder, "
                         f"e.g. -o results/{kind}")
    if target.is_symlink():
        raise SetupError(f"-o {label}: that is a symbolic link (to {os.readlink(target)}); name the folder "
                         "itself, or another output folder")
    if target.exists() and not target.is_dir():
        raise SetupError(f"-o {label}: a file of that name exists; choose another output folder")
    folder = next(p for p in target.parents if p.exists())  # where the temporary folder goes
    if not (folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)):
        raise SetupError(f"-o {label}: cannot write there ({folder} is not a writable folder)")
    if not target.exists():
        return target
    present = {p.name for p in target.iterdir()}
    if not present:
        return target
    mark = read_mark(target)
    if mark is None or mark.get("kind") != kind:
        what = "frontrheo results of another kind" if mark else "files frontrheo did not write"
        raise SetupError(f"-o {label}: folder exists and holds {what} ({_some(present)}); "
                         "choose a new folder")
    foreign = present - set(mark.get("files", [])) - {MARK} - set(extra_ok)
    if foreign:
        raise SetupError(f"-o {label}: the results folder also holds files frontrheo did not write "
                         f"({_some(foreign)}); move them or choose a new folder")
    return target


def _some(names: set[str], k: int = 3) -> str:
    names = sorted(names)
    return ", ".join(names[:k]) + (f" and {len(names) - k} more" if len(names) > k else "")


@contextmanager
def atomic_folder(out: str | Path, kind: str, inputs: Iterable[Path] = ()):
    """Yield a temporary folder that becomes the results folder ``out`` when the block
    succeeds, marked as ``kind``. ``out`` is checked first (:func:`check_target`); an
    earlier results folder of the same kind is replaced in one rename and then removed
    from the tool's temporary folder."""
    target = check_target(Path(out), kind, inputs)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.new-", dir=target.parent))
    try:
        yield tmp
        write_mark(tmp, kind)
    except BaseException:
        shutil.rmtree(tmp)
        raise
    if target.exists():
        trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
        target.rename(trash / target.name)
        tmp.rename(target)
        shutil.rmtree(trash)
    else:
        tmp.rename(target)


def remove_results(folder: Path, kind: str) -> None:
    """Delete ``folder`` if it is a ``kind`` results folder holding only its own files;
    anything else is left as it is."""
    try:
        check_target(folder, kind)
    except SetupError:
        return
    if folder.is_dir():
        trash = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
        folder.rename(trash / folder.name)
        shutil.rmtree(trash)


_TEMPORARY = re.compile(r"^\..+\.(new|old)-[A-Za-z0-9_]+$")


def remove_stale(parent: Path) -> None:
    """Remove the temporary folders an interrupted :func:`atomic_folder` left in ``parent``
    (and nothing else)."""
    for p in parent.glob(".*"):
        if p.is_dir() and not p.is_symlink() and _TEMPORARY.match(p.name):
            shutil.rmtree(p)


def atomic_file(path: Path, write: Callable[[Path], object]) -> None:
    """Write one file atomically: ``write(tmp)`` into a temporary file beside ``path``,
    renamed over ``path`` only when it succeeded."""
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def safe_name(stem: str) -> str:
    """A folder name from a recording's stem: letters, digits and ``. _ + -`` only, no
    leading dot, never empty, ``.`` or ``..``."""
    name = _UNSAFE.sub("_", stem).lstrip(".")
    return name or "recording"
