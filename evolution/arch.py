"""Which tiphys backend an evolution runs on (its config's ``arch``), shared by local and Ray runs."""

from __future__ import annotations

from dataclasses import replace

import tiphys
from tiphys.runtime import backend

from .config import ConfigError, EvolveConfig


def on_backend(cfg: EvolveConfig) -> EvolveConfig:
    """``cfg`` with the tiphys backend its evaluations run on: ``cfg.arch`` started if tiphys is not
    running yet; unset, the running backend (else the CPU), so that config.toml and Ray's workers
    name it. A running backend that ``cfg.arch`` does not ask for ("gpu" asks for either GPU backend,
    or for the CPU where ``tiphys.init("gpu")`` fell back to it) is a ConfigError: evaluating on
    another backend than the config says would be a silent wrong record (restarting Taichi would
    invalidate the caller's simulators)."""
    if cfg.arch is None:
        backend.ensure_init()
        return replace(cfg, arch=backend.current_arch())
    running = backend.current_arch()
    if running is None:
        tiphys.init(cfg.arch)
    elif cfg.arch not in (running, backend.requested_arch()) and not (cfg.arch == "gpu" and running != "cpu"):
        raise ConfigError(f"the config asks for arch {cfg.arch!r} but tiphys already runs on {running!r}: "
                          f"call tiphys.init({cfg.arch!r}) first, or leave arch unset")
    return cfg
