"""Atomic file writes: a temporary file in the target's directory, flushed, then renamed over the target.

A reader (or a rerun after a crash or kill -9) sees either the whole old file,
the whole new one or none; a failed write removes its temporary file.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

#: Prefix of the temporary files (a directory scan can recognise and remove leftovers).
TMP_PREFIX = ".tmp-"


def atomic_write(path: str | Path, content: str | Callable[[Path], object]) -> Path:
    """Write ``content`` to ``path`` atomically.

    Parameters
    ----------
    path : path
        The target; its directory is created if needed.
    content : str or callable
        The text to write, or ``content(tmp_path)``, a function that writes
        the file itself (e.g. ``Dataset.to_netcdf``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{path.name}.", dir=path.parent)
    tmp = Path(name)
    try:
        if callable(content):
            os.close(fd)
            content(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        else:
            with os.fdopen(fd, "w") as f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file a normal file's mode
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
