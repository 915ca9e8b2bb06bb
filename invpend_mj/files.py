"""Writing output files whole or not at all: a temporary name in the same folder, then rename."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .errors import InputError


def check_writable(path: str | Path) -> Path:
    """Return ``path`` as a Path if its folder exists and is writable, else raise InputError."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: cannot write: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{path}: cannot write: folder {folder} is not writable")
    if path.is_dir():
        raise InputError(f"{path}: cannot write: it is a folder")
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temporary_beside(path: Path, *, folder: bool = False) -> Path:
    """Create an empty temporary file (or folder) beside ``path`` with the permissions a plain
    ``open`` (or ``mkdir``) would give it under the user's umask, not mkstemp's private 0600."""
    make = tempfile.mkdtemp if folder else tempfile.mkstemp
    made = make(prefix=f".{path.name}.", suffix=".part", dir=path.parent if str(path.parent) else ".")
    if folder:
        tmp = Path(made)
    else:
        os.close(made[0])
        tmp = Path(made[1])
    tmp.chmod((0o777 if folder else 0o666) & ~_umask())
    return tmp


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``.

    If ``write`` raises, the temporary file is removed and ``path`` is left as it was.
    """
    path = check_writable(path)
    tmp = temporary_beside(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:  # a full disk, a file-size limit: name the user's file, not the temporary
        tmp.unlink(missing_ok=True)
        raise naming(exc, path) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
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


def write_json(path: str | Path, obj) -> Path:
    """Write ``obj`` as indented JSON to ``path``, atomically."""
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n"
    return write_atomic(path, lambda tmp: tmp.write_text(text))
