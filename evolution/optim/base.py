"""The ask/tell base class: the bookkeeping every optimiser shares (pycma / evosax style).

Minimises. ``ask()`` returns candidates (n, dim); ``tell(X, values)`` takes their values (NaN and
inf count as the worst possible) and returns metrics; ``best`` is the best (x, value) so far. The
whole state, RNG included, round-trips through ``state_dict`` / ``load_state_dict`` and ``save`` /
``load`` (written atomically), so a resumed run is identical to an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np

CHECKPOINT_FORMAT = 1


class CheckpointError(ValueError):
    pass


def previous_checkpoint(path: str) -> str:
    """Where ``save`` keeps the checkpoint it replaced: DIR/checkpoint.prev.npz for DIR/checkpoint.npz."""
    root, ext = os.path.splitext(path)
    return f"{root}.prev{ext}"


def _checksum(d: dict) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256()
    for k in sorted(d):
        a = np.ascontiguousarray(d[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class Optimizer:
    name = "base"

    def __init__(self, dim: int, *, seed: int = 0, bounds=(-1.0, 1.0)):
        if int(dim) < 1:
            raise ValueError(f"dim must be at least 1, got {dim}")
        self.dim = int(dim)
        lo, hi = np.broadcast_to(np.asarray(bounds[0], float), (self.dim,)), np.broadcast_to(
            np.asarray(bounds[1], float), (self.dim,))
        if not np.all(lo < hi):
            raise ValueError("bounds: every lower bound must be below its upper bound")
        self.lo, self.hi = lo.copy(), hi.copy()
        self.rng = np.random.default_rng(seed)
        self.generation = 0
        self.evaluations = 0
        self.best_x = None
        self.best_f = np.inf
        self._pending = None

    # ---- the interface --------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        if self._pending is not None:
            return self._pending.copy()
        X = np.clip(self._ask(), self.lo, self.hi)
        self._pending = X
        return X.copy()

    def tell(self, X, values) -> dict:
        X = np.asarray(X, float)
        f = np.asarray(values, float).reshape(-1)
        if self._pending is None or X.shape != self._pending.shape or not np.array_equal(X, self._pending):
            raise ValueError("tell: X must be exactly the array returned by the last ask()")
        if f.shape[0] != X.shape[0]:
            raise ValueError(f"tell: {X.shape[0]} candidates but {f.shape[0]} values")
        f = np.where(np.isfinite(f), f, np.inf)  # NaN and inf are the worst
        self._pending = None
        self.evaluations += len(f)
        k = int(np.argmin(f))
        if f[k] < self.best_f:
            self.best_f, self.best_x = float(f[k]), X[k].copy()
        self._tell(X, f)
        self.generation += 1
        finite = f[np.isfinite(f)]
        return {"generation": self.generation, "best": self.best_f, "generation_best": float(f[k]),
                "mean": float(finite.mean()) if finite.size else float("inf"), "evaluations": self.evaluations}

    @property
    def best(self):
        """(genome, value) of the best candidate told so far."""
        return (None if self.best_x is None else self.best_x.copy()), self.best_f

    def center(self):
        """The search distribution's centre (a genome) where the optimiser has one (CMA-ES's mean,
        often a better estimate than any one sample when fitness is noisy); None otherwise."""
        return None

    # ---- to implement ---------------------------------------------------------------------
    def _ask(self) -> np.ndarray:
        raise NotImplementedError

    def _tell(self, X: np.ndarray, f: np.ndarray) -> None:
        raise NotImplementedError

    def _arrays(self) -> dict:
        """Subclass state as a dict of numpy arrays (and scalars)."""
        return {}

    def _load_arrays(self, d: dict) -> None:
        pass

    # ---- state ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        d = {f"sub_{k}": np.asarray(v) for k, v in self._arrays().items()}
        d.update(name=np.asarray(self.name), dim=np.asarray(self.dim), lo=self.lo, hi=self.hi,
                 generation=np.asarray(self.generation), evaluations=np.asarray(self.evaluations),
                 best_f=np.asarray(self.best_f), rng=np.asarray(json.dumps(self.rng.bit_generator.state)))
        if self.best_x is not None:
            d["best_x"] = self.best_x
        if self._pending is not None:
            d["pending"] = self._pending
        return d

    def load_state_dict(self, d: dict) -> None:
        if str(d["name"]) != self.name or int(d["dim"]) != self.dim:
            raise ValueError(f"checkpoint is for {d['name']} in {int(d['dim'])} dimensions, "
                             f"not {self.name} in {self.dim}")
        self.lo, self.hi = np.array(d["lo"]), np.array(d["hi"])
        self.generation, self.evaluations = int(d["generation"]), int(d["evaluations"])
        self.best_f = float(d["best_f"])
        self.best_x = np.array(d["best_x"]) if "best_x" in d else None
        self._pending = np.array(d["pending"]) if "pending" in d else None
        self.rng.bit_generator.state = json.loads(str(d["rng"]))
        self._load_arrays({k[4:]: np.array(v) for k, v in d.items() if k.startswith("sub_")})

    def save(self, path: str) -> None:
        """Write the whole state to ``path`` (.npz) with its format version and checksum,
        atomically; the checkpoint it replaces is kept as ``previous_checkpoint(path)``."""
        d = self.state_dict()
        d.update(format=np.asarray(CHECKPOINT_FORMAT), checksum=np.asarray(_checksum(d)))
        tmp = f"{path}.tmp{os.getpid()}.npz"
        try:
            with open(tmp, "wb") as f:
                np.savez(f, **d)
                f.flush()
                os.fsync(f.fileno())
        except BaseException:  # a failed write leaves no temporary behind
            if os.path.exists(tmp):
                os.remove(tmp)
            raise
        if os.path.exists(path):
            os.replace(path, previous_checkpoint(path))
        os.replace(tmp, path)

    def load(self, path: str) -> None:
        """Load a checkpoint written by ``save``; a damaged, foreign or mismatched file raises
        CheckpointError naming it (and the previous checkpoint, where there is one)."""
        prev = previous_checkpoint(path)
        hint = f"; the previous checkpoint {prev} is intact: move it to {path} to resume from it" \
            if os.path.exists(prev) and prev != path else ""
        try:
            with np.load(path, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise
        except Exception as e:  # noqa: BLE001 - zip, pickle or header errors: all mean a damaged file
            raise CheckpointError(f"{path}: damaged or not a checkpoint ({type(e).__name__}: {e}){hint}") from None
        if "format" in d:  # older checkpoints carry neither field
            fmt = int(d.pop("format"))
            if fmt != CHECKPOINT_FORMAT:
                raise CheckpointError(f"{path}: checkpoint format {fmt} is not this version's {CHECKPOINT_FORMAT}")
            if str(d.pop("checksum", "")) != _checksum(d):
                raise CheckpointError(f"{path}: checksum mismatch, the file is damaged{hint}")
        try:
            self.load_state_dict(d)
        except (KeyError, ValueError) as e:
            raise CheckpointError(f"{path}: not this run's checkpoint ({e})") from None
