"""The creatures' shipped behaviours: ``creatures/behaviours/NAME.npz`` (a run's best.npz) with
its log, and ``manifest.json``: how each was made and its success on 64 held-out starts (seed 0),
measured by ``python -m creatures.shipped [NAME ...]``. The tests check each on other draws."""

from __future__ import annotations

import json
import os
import sys
import time

from evolution.files import atomic_write_text

SHIPPED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "behaviours")
MANIFEST = os.path.join(SHIPPED, "manifest.json")


def names() -> list:
    return sorted(f[:-4] for f in os.listdir(SHIPPED) if f.endswith(".npz")) if os.path.isdir(SHIPPED) else []


def path(name: str) -> str | None:
    """The shipped file of ``name``, or None."""
    p = os.path.join(SHIPPED, f"{name}.npz")
    return p if os.path.exists(p) else None


def manifest() -> dict:
    if not os.path.exists(MANIFEST):
        return {}
    with open(MANIFEST, encoding="utf-8") as f:
        return json.load(f)


def main(argv=None) -> int:
    import tiphys

    from .run import measure

    tiphys.init("cpu")
    m = manifest()
    for name in (argv if argv is not None else sys.argv[1:]) or names():
        if path(name) is None:
            print(f"creatures.shipped: error: not shipped: {name}", file=sys.stderr)
            return 2
        t0 = time.perf_counter()
        r = measure(name, 64, seed=0)
        m.setdefault(name, {})["measured"] = {"nominal": {k: r[k] for k in ("success_rate", "success_ci",
                                                                            "successes", "starts", "seed", "stream")}}
        m[name]["measured"]["nominal"]["wall_s"] = round(time.perf_counter() - t0, 1)
        atomic_write_text(MANIFEST, json.dumps(m, indent=1, sort_keys=True) + "\n")
        print(name, f"{r['successes']}/{r['starts']}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
