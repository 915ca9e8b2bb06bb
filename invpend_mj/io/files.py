"""Output files: written whole or not at all, and never in place of what the path really is.

* A regular file (or a new path) is written to a temporary name beside it, then renamed over it;
  a temporary name is unique to its writer (``mkstemp``), so two processes writing one path
  never mix their bytes: the last complete file wins.
* A symbolic link is followed: its final target is written that way, and the link stays.
* A path that is not a regular file (a device such as ``/dev/null``, a FIFO, ``/dev/stdout``)
  is written in place: opened and written, never replaced.
* ``-`` (where a command allows it, ``--json -``) is standard output.
* An output is never a file the command reads (:func:`check_not_inputs`: one inode, whatever the path).
* A folder of files we wrote is known by its :func:`manifest` (path, size, SHA-256 of each); only what
  it lists, unchanged, is ever replaced, and anything else there (:func:`strangers`) is the user's.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Callable, Collection
from pathlib import Path, PurePosixPath

import numpy as np

from invpend_mj.errors import InputError

STDOUT = "-"
"""The output path that means standard output."""


def is_special(path: str | Path) -> bool:
    """Return True if ``path`` (links followed) exists and is neither a regular file nor a folder."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def real_target(path: str | Path) -> Path:
    """Return the file a path names once its symbolic links are followed (the path itself if none)."""
    return Path(os.path.realpath(path))


def check_writable(path: str | Path, *, flag: str | None = None) -> Path:
    """Return ``path`` as a Path if it can be written, else raise InputError naming it (and ``flag``)."""
    path = Path(path)
    where = f"{flag} {path}" if flag else str(path)
    if is_special(path):
        if not os.access(path, os.W_OK):
            raise InputError(f"{where}: cannot write: permission denied")
        return path
    real = real_target(path)
    folder = real.parent
    if not folder.is_dir():
        raise InputError(f"{where}: cannot write: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{where}: cannot write: folder {folder} is not writable")
    if real.is_dir():
        raise InputError(f"{where}: cannot write: it is a folder")
    return path


def check_distinct(outputs: dict[str, str | Path | None]) -> None:
    """Raise InputError if two options (flag -> path) name the same regular file."""
    seen: dict[Path, str] = {}
    for flag, path in outputs.items():
        if not path or path == STDOUT or is_special(path):
            continue
        real = real_target(path)
        if real in seen:
            raise InputError(f"{seen[real]} and {flag} name the same file {path}; give each its own")
        seen[real] = flag


def check_not_inputs(inputs: dict[str, Path], outputs: dict[str, str | Path]) -> None:
    """Raise InputError if an output (flag -> path) is a file the command reads (its name in messages -> path).

    One file is one inode (device and inode number), so the same path, a symbolic link to it (any
    chain, relative or not) and a hard link are all caught; an output that does not exist yet
    cannot be an input.
    """
    read: dict[tuple[int, int] | None, str] = {_inode(path): name for name, path in inputs.items()}
    read.pop(None, None)
    for flag, out in outputs.items():
        hit = read.get(_inode(out)) if str(out) != STDOUT else None
        if hit is not None:
            raise InputError(f"{flag} {out}: is the same file as the {hit} this command reads; give another file")


def _inode(path: str | Path) -> tuple[int, int] | None:
    """Return the (device, inode) of the file ``path`` names, links followed (None if it cannot be seen)."""
    try:
        st = os.stat(path)
    except OSError:  # a missing input is refused where it is read; a missing output is new
        return None
    return st.st_dev, st.st_ino


def manifest(folder: Path, *, besides: Collection[str] = ()) -> list[dict[str, str | int]]:
    """Return what ``folder`` holds: each regular file under it (but the relative paths ``besides``) as its
    relative path ("figures/a.png"), its size in bytes and its SHA-256, sorted by path."""
    return [
        {"path": rel, "bytes": (path := folder / rel).stat().st_size, "sha256": _sha256(path)}
        for rel in sorted(
            p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file() and not p.is_symlink()
        )
        if rel not in besides
    ]


def strangers(folder: Path, listed: list[dict[str, str | int]], *, besides: Collection[str] = ()) -> list[str]:
    """Return what under ``folder`` a :func:`manifest` ``listed`` does not hold as it is there: a file it does not
    name or whose bytes changed, a link, a folder that holds none of its files (as "name/"); sorted relative
    paths. The relative paths ``besides`` are taken as they are (if they are regular files)."""
    files = {str(e["path"]): e for e in listed}
    folders = {p.as_posix() for rel in files for p in PurePosixPath(rel).parents if p != PurePosixPath(".")}
    found = []

    def visit(where: Path, prefix: str) -> None:
        for entry in sorted(where.iterdir()):
            rel = prefix + entry.name
            if entry.is_symlink() or not (entry.is_file() or entry.is_dir()):
                found.append(rel)
            elif entry.is_dir():
                if rel in folders:
                    visit(entry, rel + "/")
                else:
                    found.append(rel + "/")
            elif rel not in besides and not _same(entry, files.get(rel)):
                found.append(rel)

    visit(folder, "")
    return found


def _same(path: Path, entry: dict[str, str | int] | None) -> bool:
    return entry is not None and path.stat().st_size == entry["bytes"] and _sha256(path) == entry["sha256"]


def _sha256(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temporary_beside(path: Path, *, folder: bool = False, hidden: bool = True) -> Path:
    """Create an empty temporary file (or folder) beside ``path``, unique to this writer, with the
    permissions a plain ``open`` (or ``mkdir``) would give it under the user's umask (not mkstemp's
    private 0600). Named ``.NAME.<random>.part``, or ``NAME.<random>.part`` if not ``hidden``."""
    prefix = f".{path.name}." if hidden else f"{path.name}."
    where = path.parent if str(path.parent) else Path(".")
    if folder:
        tmp = Path(tempfile.mkdtemp(prefix=prefix, suffix=".part", dir=where))
    else:
        fd, name = tempfile.mkstemp(prefix=prefix, suffix=".part", dir=where)
        os.close(fd)
        tmp = Path(name)
    tmp.chmod((0o777 if folder else 0o666) & ~_umask())
    return tmp


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file, then put its bytes at ``path`` (module docstring).

    If ``write`` raises (or a signal interrupts it), the temporary file is removed and ``path``
    is left as it was.
    """
    path = check_writable(path)
    special = is_special(path)
    real = real_target(path)
    scratch = Path(tempfile.mkdtemp(prefix="invpend-")) if special else None
    tmp = scratch / real.name if scratch is not None else temporary_beside(real)
    try:
        write(tmp)
        if scratch is not None:
            with open(tmp, "rb") as src, open(path, "wb") as dst:
                shutil.copyfileobj(src, dst)
        else:
            os.replace(tmp, real)
    except OSError as exc:  # a full disk, a file-size limit: name the user's file, not the temporary
        raise naming(exc, path) from None
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
    return path


def naming(exc: OSError, path: Path) -> OSError:
    """Return ``exc`` as an OSError whose filename is ``path`` (for the CLI's one-line message)."""
    return OSError(exc.errno, exc.strerror or str(exc), str(path))


def to_jsonable(value):
    """Return ``value`` with numpy arrays and scalars turned into lists and floats, and non-finite
    floats (a settling time never reached, a diverged twin) into None (JSON null)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: str | Path, obj) -> str:
    """Write ``obj`` as indented JSON to ``path`` (``-``: standard output); return what was written, for messages."""
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n"
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return "standard output"

    def write(tmp: Path) -> None:
        tmp.write_text(text)

    return str(write_atomic(path, write))


def versions() -> dict[str, str]:
    """Return the versions of the package and of the libraries that shape its numbers (every output records them)."""
    import control  # here: the command line starts without python-control (tests/test_startup.py)
    import mcap
    import mujoco

    from invpend_mj import __version__

    return {
        "invpend_mj": __version__,
        "mujoco": mujoco.__version__,
        "control": control.__version__,
        "numpy": np.__version__,
        "mcap": mcap.__version__,
    }
