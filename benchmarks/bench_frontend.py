"""Where the step kernel's Python frontend spends its time: per inlined Taichi function.

Even with a warm offline cache, every process turns each kernel's Python source into Taichi's IR
again (the cache is looked up by that IR): for the step kernel about a tenth of ``dogevo evolve``'s
start-up. This builds a Simulator of the report's dog (``--model``) and times every inlined
``ti.func`` call while the step kernel is translated: calls, exclusive seconds (its own body, not
the functions it calls; the timing itself adds to them) and expressions created (a proxy for the
IR it adds), the largest first.
``--plain`` leaves Taichi's own matrix operations in place of tiphys.frontend_ops (for the A/B).
Prints JSON.

    python -m benchmarks.bench_frontend [--model out/dog/dog.xml] [--top 25] [--plain]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import sys
import time
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=os.path.join(ROOT, "out", "dog", "dog.xml"))
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--plain", action="store_true", help="Taichi's own matrix operations")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.model):
        sys.exit(f"bench_frontend: {a.model}: no such model file (dogevo export-mjcf out/dog writes the dog's)")
    from evolution.quiet import stdout_to_stderr

    with stdout_to_stderr():
        from taichi.lang import expr, impl, kernel_impl, matrix_ops

        plain = {n: getattr(matrix_ops, n) for n in dir(matrix_ops)} if a.plain else None
        import tiphys
        if plain is not None:
            for name, fn in plain.items():
                setattr(matrix_ops, name, fn)
        tiphys.init("cpu")

    count = [0]
    expr_init = expr.Expr.__init__

    def counted(self, *args, **kw):
        count[0] += 1
        expr_init(self, *args, **kw)

    stats = collections.defaultdict(lambda: [0, 0.0, 0])  # calls, exclusive s, exclusive expressions
    stack = []
    call = kernel_impl.Func.__call__

    def timed(self, *args, **kw):
        if impl.get_runtime().compiling_callable is None:
            return call(self, *args, **kw)
        t, c = time.perf_counter(), count[0]
        stack.append([0.0, 0])
        try:
            return call(self, *args, **kw)
        finally:
            dt, dc = time.perf_counter() - t, count[0] - c
            inner = stack.pop()
            s = stats[self.func.__name__]
            s[0] += 1
            s[1] += dt - inner[0]
            s[2] += dc - inner[1]
            if stack:
                stack[-1][0] += dt
                stack[-1][1] += dc

    materialize = kernel_impl.Kernel.materialize
    total = {}

    def timed_materialize(self, key=None, args=None, arg_features=None):
        t, c = time.perf_counter(), count[0]
        out = materialize(self, key, args, arg_features)
        if self.func.__name__ == "kernel_step":
            total["seconds"] = total.get("seconds", 0.0) + time.perf_counter() - t
            total["expressions"] = total.get("expressions", 0) + count[0] - c
        return out

    expr.Expr.__init__, kernel_impl.Func.__call__ = counted, timed
    kernel_impl.Kernel.materialize = timed_materialize
    with warnings.catch_warnings(), stdout_to_stderr():
        warnings.simplefilter("ignore")
        tiphys.Simulator(tiphys.load_mjcf(a.model), 8)  # builds and launches the step kernel (forward)
    rows = sorted(stats.items(), key=lambda kv: -kv[1][1])[: a.top]
    print(json.dumps({"benchmark": "step kernel frontend", "model": a.model, "plain_matrix_ops": a.plain,
                      "kernel_step_frontend_s": round(total.get("seconds", 0.0), 3),
                      "kernel_step_expressions": total.get("expressions", 0),
                      "inlined_calls": sum(s[0] for s in stats.values()),
                      "top_exclusive": [{"function": n, "calls": s[0], "seconds": round(s[1], 4), "expressions": s[2]}
                                        for n, s in rows]}, indent=1))


if __name__ == "__main__":
    main()
