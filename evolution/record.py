"""Measure the shipped behaviours and compositions on drawn starts and write the rates into their
manifests (``evolution/behaviours/manifest.json``, ``evolution/compositions/manifest.json``), for
maintainers after a behaviour is shipped or the engine's rounding changes:

    python -m evolution.record [NAME ...] [--starts 64] [--seed 0]

Each gets ``measured``: under ``nominal`` and ``refined`` physics (and, for land behaviours, in
MuJoCo through evolution.transfer), its success on ``--starts`` starts drawn from the held-out
stream (seed ``--seed``), with the Wilson 95% interval. The tests
check every shipped one against its nominal rate on other draws (tests/evolution/test_shipped*.py).
"""

from __future__ import annotations

import argparse
import sys
import time

from .behaviours import SHIPPED as BEHAVIOURS
from .behaviours import load_behaviour, manifest, shipped_names, write_manifest
from .composition.compose import SHIPPED as COMPOSITIONS
from .composition.compose import composition_manifest, load_composition, shipped_compositions
from .measure import measure_behaviour, measure_composition


def measured(run, what, n_starts: int, seed: int, mujoco: bool = False) -> dict:
    """{"nominal": rate, "refined": rate[, "mujoco": rate]}: each with its Wilson interval and wall time."""
    out = {}
    runs = [(p, {"physics": p}) for p in ("nominal", "refined")]
    runs += [("mujoco", {"engine": "mujoco"})] if mujoco else []
    for label, kw in runs:
        t0 = time.perf_counter()
        r = run(what, n_starts=n_starts, seed=seed, **kw)
        out[label] = {k: r[k] for k in ("success_rate", "success_ci", "successes", "starts", "seed", "stream")}
        out[label]["wall_s"] = round(time.perf_counter() - t0, 1)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m evolution.record", description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="*", help="shipped behaviours and compositions (default: all)")
    p.add_argument("--starts", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    import tiphys

    tiphys.init("cpu")
    behaviours, compositions = shipped_names(), shipped_compositions()
    names = a.names or behaviours + compositions
    unknown = [n for n in names if n not in behaviours and n not in compositions]
    if unknown:
        print(f"evolution.record: error: not shipped: {', '.join(unknown)}", file=sys.stderr)
        return 2
    bm, cm = manifest(), composition_manifest()
    for name in names:
        if name in behaviours:
            land = load_behaviour(name)[0].env == "land"  # land behaviours also in MuJoCo (evolution.transfer)
            bm.setdefault(name, {})["measured"] = m = measured(measure_behaviour, name, a.starts, a.seed, land)
            write_manifest(BEHAVIOURS, bm)
        else:
            cm.setdefault(name, {})["measured"] = m = measured(measure_composition, load_composition(name),
                                                               a.starts, a.seed)
            write_manifest(COMPOSITIONS, cm)
        print(name, " ".join(f"{k} {v['successes']}/{v['starts']} ({v['wall_s']} s)" for k, v in m.items()),
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
