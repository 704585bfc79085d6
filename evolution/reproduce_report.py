"""The report of a ``dogevo reproduce`` run: ``report.md`` and ``index.html`` from its rows (what
evolution.reproduce measured of every behaviour and composition)."""

from __future__ import annotations

import os


def _drawn(d) -> str:
    lo, hi = d["success_ci"]
    return f"{d['successes']}/{d['starts']} ({100 * lo:.0f}-{100 * hi:.0f}%)"


def write_index_page(out, rows, comps, quick, seed) -> str:
    """out/index.html: every behaviour's and composition's video, success and figures, offline."""
    from renders.html import write_index

    cmd = f"dogevo reproduce --out DIR{' --quick' if quick else ''}{f' --seed {seed}' if seed else ''}"
    sections = [{"heading": "Behaviours", "command": cmd, "table": {
        "columns": ["task", "generations", "wall time", "named conditions", "drawn held-out starts (95% CI)"],
        "rows": [[r["task"], r["generations"], f"{r['wall_s'] / 60:.1f} min", f"{100 * r['success_rate']:.0f}%",
                  _drawn(r["drawn"])] for r in rows]}}]
    for r in rows:
        sections.append({"heading": r["task"], "videos": [r["video"]], "images": r["figures"],
                         "command": f"dogevo eval {os.path.join('runs', r['task'])} --starts {r['drawn']['starts']}"})
    for c in comps:
        sections.append({"heading": f"composition {c['name']}", "videos": [c["video"]],
                         "text": f"success on its named conditions: {100 * c['success_rate']:.0f}%; on "
                                 f"{c['drawn']['starts']} drawn held-out starts: {_drawn(c['drawn'])}",
                         "command": f"dogevo compose {c['name']} --starts {c['drawn']['starts']}"})
    return write_index(out, "The report, reproduced" + (" (quick: toy sizes, not results)" if quick else ""),
                       sections)


def report_markdown(rows, comps, quick, seed, wall, compute, stages=()) -> str:
    """out/report.md's text: every behaviour's and composition's row, every stage's, the figures."""
    cmd = f"dogevo reproduce --out DIR{' --quick' if quick else ''}{f' --seed {seed}' if seed else ''}"
    lines = ["# The report, reproduced", "",
             f"Command: `{cmd}`{' (quick: toy sizes, not results)' if quick else ''}. The evolutions and "
             f"tunings took {compute / 3600:.2f} h in all on this machine (each run's own wall time, summed "
             f"over its stages; a run killed and resumed counts the time before the kill); this last "
             f"invocation, which found the finished runs and did the rest, {wall / 60:.1f} min.", "",
             "## Behaviours (evaluation conditions, never trained on)", "",
             "| task | population | generations | stages | starts from | wall time | success | drawn starts (95% CI) "
             "| dog-steps/s | video |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['task']} | {r['population']} | {r['generations']} | {r['stages']} | {r['init']} | "
                     f"{r['wall_s'] / 60:.1f} min | {100 * r['success_rate']:.0f}% | {_drawn(r['drawn'])} | "
                     f"{r['dog_steps_per_s']:,} | [{os.path.basename(r['video'])}]({r['video']}) |")
    lines += ["", "## Compositions", "",
              "| composition | success | drawn starts (95% CI) | behaviours used per condition | video |",
              "|---|---|---|---|---|"]
    for c in comps:
        seqs = "; ".join(" > ".join(b for b, _ in o["behaviours"]) for o in c["conditions"])
        lines.append(f"| {c['name']} | {100 * c['success_rate']:.0f}% | {_drawn(c['drawn'])} | {seqs} | "
                     f"[{os.path.basename(c['video'])}]({c['video']}) |")
    lines += ["", "## Every stage", "",
              "Each experiment's stages run in order, each from the one before's best; a composition's "
              "tuning evolves one behaviour inside the sequence. Success is each stage's best on the "
              "evaluation conditions.", "",
              "| stage | generations | wall time | success |", "|---|---|---|---|"]
    for st in stages:
        wall_s, rate = st.get("wall_s"), st.get("success_rate")
        done = f"{st['stopped_at']} / {st['generations']} (stopped early)" if "stopped_at" in st else \
            f"{st['done']} / {st['generations']}"
        lines.append(f"| {st['stage']} | {done} | "
                     f"{'' if wall_s is None else f'{wall_s / 60:.1f} min'} | "
                     f"{'' if rate is None else f'{100 * rate:.0f}%'} |")
    lines += ["", "## Figures", ""]
    for r in rows:
        for p in r["figures"]:
            lines.append(f"![{r['task']}: {os.path.basename(p)[:-4]}]({p})")
    return "\n".join(lines) + "\n"
