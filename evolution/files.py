"""Writing a run's files so that nothing is lost: every file is written whole to a temporary name
in its folder, flushed to disk, then renamed over the old one (a crash leaves the old file or the
new one, never half of either; a failed write leaves no temporary behind)."""

from __future__ import annotations

import contextlib
import os

import numpy as np


@contextlib.contextmanager
def _replacing(path: str, suffix: str, mode: str):
    """An open temporary file beside ``path``; on a clean exit it is flushed, synced and renamed
    over ``path``, on an error removed."""
    tmp = f"{path}.tmp{os.getpid()}{suffix}"
    try:
        with open(tmp, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def atomic_write_text(path: str, text: str) -> None:
    with _replacing(path, "", "w") as f:
        f.write(text)


def atomic_savez(path: str, **arrays) -> None:
    """np.savez into ``path`` (which should end in .npz), atomically."""
    with _replacing(path, ".npz", "wb") as f:
        np.savez(f, **arrays)
