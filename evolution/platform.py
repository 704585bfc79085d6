"""Which numbers this machine gives: a fingerprint of the engine's rounding, and the shipped
behaviours' and compositions' outcomes recorded per fingerprint.

Taichi compiles every kernel for the host CPU with fast math, so two CPU models (an AVX-512 Xeon,
an AVX2 EPYC) vectorise the same kernel differently and round differently. Each machine is
deterministic, but a dog's contact-rich run is chaotic: a behaviour that succeeds on a marginal
evaluation condition on one may miss it on the other (measured: the same commit's stand-up gave
[T, T, T, F] on the Xeon and [F, T, T, F] on a Zen 3 EPYC). Outcomes are therefore recorded per
platform, under ``fingerprint()``: the hash of a short run of the dog on land and in water that
exercises the whole step, so a machine that rounds any stage differently gets another one.

    python -m evolution.platform              # this machine's fingerprint and CPU
    python -m evolution.platform record NOTE  # record every shipped outcome for it

``tests/evolution/test_shipped*.py`` check the exact outcomes on a recorded platform and, on any
other, the claim that survives rounding (see there).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import warnings

import numpy as np

PLATFORMS = os.path.join(os.path.dirname(__file__), "platforms.json")
_cache: dict = {}


def cpu_name() -> str:
    """The CPU's model name and its widest vector extension, from /proc/cpuinfo where there is one."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            info = f.read()
    except OSError:
        import platform

        return platform.processor() or platform.machine()
    name = next((ln.split(":", 1)[1].strip() for ln in info.splitlines() if ln.startswith("model name")), "?")
    flags = next((ln.split(":", 1)[1].split() for ln in info.splitlines() if ln.startswith("flags")), [])
    vec = "avx512f" if "avx512f" in flags else "avx2" if "avx2" in flags else "sse"
    return f"{name} ({vec})"


def fingerprint(cached: bool = True) -> str:
    """16 hex digits of the hash of the dog's final state after 600 steps on land (contacts,
    self-collision, joint limits) and 300 in water cut by the surface, 8 worlds each, with the
    dog's 10 PGS iterations: equal on two machines only if they round the step alike. Computed
    once per process (about 5 s) unless ``cached`` is False."""
    if cached and "fp" in _cache:
        return _cache["fp"]
    import tiphys
    from dog.build import build_dog

    tiphys.backend.ensure_init()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog(ground=True)
    h = hashlib.sha256()
    for water, steps in ((None, 600), (tiphys.Water(level=0.15), 300)):
        sim = tiphys.Simulator(model, 8, water=water, iterations=10)
        t = np.arange(steps) * model.timestep
        phase = np.linspace(0.0, np.pi, model.nu) + np.arange(8)[:, None, None] * 0.3
        u = 0.6 * np.sin(2.0 * np.pi * 1.5 * t[None, :, None] + phase)  # (8, steps, nu)
        for k in range(0, steps, 10):
            sim.set_ctrl(u[:, k])
            sim.step(10)
        h.update(np.ascontiguousarray(np.concatenate([sim.qpos(), sim.qvel()], axis=1)).tobytes())
    _cache["fp"] = h.hexdigest()[:16]
    return _cache["fp"]


def platforms() -> dict:
    """{fingerprint: {"cpu", "note", "behaviours": {name: [success]}, "compositions": {name:
    {"success": [...], "behaviours": [[name, ...] per condition]}}}} as recorded."""
    if not os.path.exists(PLATFORMS):
        return {}
    with open(PLATFORMS, encoding="utf-8") as f:
        return json.load(f)


def recorded_here() -> dict | None:
    """This machine's recorded outcomes, or None if its fingerprint was never recorded."""
    return platforms().get(fingerprint())


def record(note: str) -> dict:
    """Run every shipped behaviour and composition on its evaluation conditions here and record the
    outcomes under this machine's fingerprint (written atomically); returns the entry."""
    from .behaviours import load_behaviour, shipped_names
    from .compose import Composer, composition_manifest, load_composition
    from .evaluate import Evaluator

    entry = {"cpu": cpu_name(), "note": note, "behaviours": {}, "compositions": {}}
    for name in shipped_names():
        task, spec, genome = load_behaviour(name)
        out = Evaluator(task, 1, spec, conditions="evaluate").outcomes(genome[None])
        entry["behaviours"][name] = [bool(o["success"]) for o in out]
    for name in sorted(composition_manifest()):  # those with outcomes on record
        out = Composer(load_composition(name)).run()
        entry["compositions"][name] = {"success": [bool(o["success"]) for o in out],
                                       "behaviours": [[b for b, _ in o["behaviours"]] for o in out]}
    table = platforms()
    table[fingerprint()] = entry
    tmp = f"{PLATFORMS}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(table, f, indent=1, sort_keys=True)
    os.replace(tmp, PLATFORMS)
    return entry


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["record"]:
        if len(argv) < 2:
            print("usage: python -m evolution.platform record NOTE", file=sys.stderr)
            return 2
        entry = record(" ".join(argv[1:]))
        print(json.dumps({"fingerprint": fingerprint(), **entry}, indent=1))
        return 0
    if argv:
        print("usage: python -m evolution.platform [record NOTE]", file=sys.stderr)
        return 2
    print(json.dumps({"fingerprint": fingerprint(), "cpu": cpu_name(), "recorded": recorded_here() is not None}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
