"""The creatures' seed streams: train, validation and test draws, as the dog's (evolution.starts),
keyed apart from them so that no creature draw is ever one of the dog's."""

from __future__ import annotations

import numpy as np

from evolution.starts import STREAMS

CREATURE_KEY = 7  # in every creature draw's seed sequence: never one of the dog's draws


def rng(stream: str, seed: int, *more: int) -> np.random.Generator:
    """The generator of draw ``seed`` of ``stream`` (``more``: e.g. a training generation)."""
    if stream not in STREAMS:
        raise ValueError(f"unknown seed stream {stream!r}; streams: {', '.join(STREAMS)}")
    return np.random.default_rng(np.random.SeedSequence([CREATURE_KEY, STREAMS[stream], int(seed), *map(int, more)]))
