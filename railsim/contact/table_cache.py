"""Disk cache of computed wheel/rail pairs, so that a fresh process does not solve the contact geometry again.

Solving the contact geometry of S1002/60E1 on the default 3001-point grid
takes about 2.7 s; every command line call and every study worker used to
pay it once per process.  A pair is stored under a key that covers all it
was computed from: the profile names, the content digest of profile files,
every numerical argument of :func:`railsim.contact.pair.profile_pair`, the
source of the ``railsim.contact`` package (a code change computes afresh)
and the NumPy version.  Entries are pickles (about 0.8 MB) written
atomically next to the compiled models, in ``$RAILSIM_CACHE/contact`` (see
:func:`modelgen.build.cache_root`); ``RAILSIM_CONTACT_CACHE=0`` turns the
cache off.  An unreadable entry is ignored and replaced.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path

import numpy as np

from railsim.atomic import atomic_write

PACKAGE_DIR = Path(__file__).resolve().parent
#: Environment variable that turns the cache off when set to 0.
SWITCH = "RAILSIM_CONTACT_CACHE"


def enabled() -> bool:
    """Whether computed pairs are read from and written to disk."""
    return os.environ.get(SWITCH, "1").strip() not in ("0", "", "no", "off", "false")


def _source_digest() -> bytes:
    """Digest of the ``railsim.contact`` sources: the code that computed an entry."""
    h = hashlib.sha256()
    for src in sorted(PACKAGE_DIR.glob("*.py")):
        h.update(src.name.encode() + b"\0" + src.read_bytes())
    return h.digest()


def cache_key(arguments: tuple) -> str:
    """Key of a pair computed from ``arguments`` (names, file digests and numbers, all hashable plain values)."""
    h = hashlib.sha256(b"contact-pair\0")
    h.update(repr(arguments).encode())
    h.update(_source_digest())
    h.update(f"numpy={np.__version__}".encode())
    return h.hexdigest()


def _entry(key: str) -> Path:
    from modelgen.build import cache_root

    return cache_root() / "contact" / f"{key}.pickle"


def load(key: str):
    """The stored pair of ``key``, or None when there is none (or it cannot be read)."""
    if not enabled():
        return None
    path = _entry(key)
    try:
        with path.open("rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        return None
    except Exception:  # a truncated or foreign file: compute afresh and replace it
        return None


def store(key: str, result) -> None:
    """Store ``result`` under ``key``; a cache that cannot be written is skipped silently."""
    if not enabled():
        return

    def write(tmp: Path) -> None:
        with tmp.open("wb") as f:
            pickle.dump(result, f, protocol=pickle.HIGHEST_PROTOCOL)

    try:
        atomic_write(_entry(key), write)
    except OSError:
        pass
