"""Writing a run's files so that nothing is lost: every file is written whole to a temporary name
in its folder, flushed to disk, then renamed over the old one (a crash leaves the old file or the
new one, never half of either)."""

from __future__ import annotations

import os

import numpy as np


def _commit(tmp: str, path: str) -> None:
    os.replace(tmp, path)


def atomic_write_text(path: str, text: str) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        _commit(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def atomic_savez(path: str, **arrays) -> None:
    """np.savez into ``path`` (which should end in .npz), atomically."""
    tmp = f"{path}.tmp{os.getpid()}.npz"
    try:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        _commit(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
