"""`dogevo reproduce --quick`: every experiment end to end at toy sizes, and a rerun resumes."""

import json
import os
import subprocess
import sys

import cv2

from evolution.reproduce import EXPERIMENTS

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_reproduce_quick_writes_the_report_videos_and_figures(tmp_path):
    """A quick run with --part water evolves, tunes, measures and renders the water half only and
    writes no report; the full quick run then finds those done and measured (it measures none of
    them again), evolves the rest, and writes report.md with one row per behaviour,
    a decodable video per behaviour and composition, each composition's success on drawn starts
    with its interval, and the figures it links, its progress bar ending at 100% of the planned
    work exactly; a second run finds every behaviour done, does not evolve again, starts its bar at
    100%, and reports the same evolution and tuning wall time (the runs' own, summed over stages
    and resumes); --status then shows every stage done and the report written, and the report has
    a row for every stage; its index.html, opened in headless Chromium, plays every video and loads
    every figure."""
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "evolution.cli", "reproduce", "--quick", "--out", str(out)]
    water = [e.task for e in EXPERIMENTS if e.task.startswith("swim")]
    # --threads given, as two --part runs sharing a machine would; all of its cores, so that the run
    # uses the suite's water kernel (Taichi compiles a kernel per thread count: a one-thread water
    # kernel would be one more compilation of over two minutes on a fresh machine)
    threads = ["--threads", str(os.cpu_count())]
    half = subprocess.run(cmd + ["--part", "water"] + threads, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert half.returncode == 0, half.stderr[-2000:]
    assert not (out / "report.md").exists()
    assert sorted(p.name for p in (out / "runs").iterdir() if "stage" not in p.name) == sorted(water)
    assert sorted(p.name for p in (out / "videos").iterdir()) == sorted(f"{t}.webm" for t in water + ["compose-water"])
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "rows").iterdir()}
    assert sorted(kept) == sorted(f"{t}.json" for t in water + ["compose-water"])
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stderr.count("already done") == len(water)  # the water half was done by the --part run
    assert all((out / "rows" / n).stat().st_mtime_ns == t for n, t in kept.items())  # and measured there
    assert "reproduce: 100%" in r.stderr and "reproduce:   0%" not in r.stderr
    report = (out / "report.md").read_text()
    for e in EXPERIMENTS:
        assert f"| {e.task} | 4 | {len(e.stages)} | {len(e.stages)} |" in report  # one generation per stage
        cap = cv2.VideoCapture(str(out / "videos" / f"{e.task}.webm"))
        ok, frame = cap.read()
        assert ok and frame.shape == (180, 320, 3)
    for name in ("land", "land-to-light", "water"):
        assert f"| {name} |" in report and (out / "videos" / f"compose-{name}.webm").stat().st_size > 1000
    for c in json.loads((out / "report.json").read_text())["compositions"]:  # each also on drawn starts
        lo, hi = c["drawn"]["success_ci"]
        assert c["drawn"]["starts"] == 4 and lo <= c["drawn"]["success_rate"] <= hi
        assert f"| {c['drawn']['successes']}/4 (" in report
    page = (out / "index.html").read_text()
    assert all(f'src="videos/{e.task}.webm"' in page for e in EXPERIMENTS)
    from tests.renders.test_html import CHROMIUM, page_check

    if CHROMIUM:  # the page as a browser shows it: every video plays, every figure loads
        check = page_check(str(out / "index.html"))
        assert check["videos"] and all(v["error"] == 0 and v["ready"] >= 2 and v["duration"] > 0
                                       for v in check["videos"])
        assert check["images"] and all(i["ok"] for i in check["images"])
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("(")[-1].rstrip(")")).exists()
    first = json.loads((out / "report.json").read_text())
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0 and again.stderr.count("already done") == len(EXPERIMENTS)
    assert "reproduce: 100%" in again.stderr and "reproduce:   0%" not in again.stderr
    # the rerun evolves nothing, and still reports the evolutions' own wall time, not its own
    second = json.loads((out / "report.json").read_text())
    assert second["evolution_and_tuning_s"] == first["evolution_and_tuning_s"] > 0
    st = subprocess.run(cmd + ["--status", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    st = json.loads(st.stdout)
    assert st["fraction"] == 1.0 and st["report"] and all(r["done"] == r["generations"] for r in st["stages"])
    report = (out / "report.md").read_text()  # every stage of the plan has its row, done, with a success rate
    for r in st["stages"]:
        assert f"| {r['stage']} | {r['generations']} / {r['generations']} | " in report
        assert f"{100 * r['success_rate']:.0f}% |" in report.split(f"| {r['stage']} |")[1].splitlines()[0]


def test_a_run_directory_is_evolved_by_one_process_at_a_time(tmp_path):
    """While this process holds a run directory's lock, another process that tries to evolve it gets
    a clear error instead of sharing its checkpoint and log; taking it again here is a no-op; once
    finish_run has written the summary, the other process can take it."""
    from evolution.run import finish_run, lock_run

    lock_run(str(tmp_path))
    lock_run(str(tmp_path))
    code = f"from evolution.run import lock_run; lock_run({str(tmp_path)!r})"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and f"another process (pid {os.getpid()}) is evolving this run directory" in r.stderr
    finish_run(str(tmp_path), {"wall_s": 1.0})
    assert json.loads((tmp_path / "summary.json").read_text()) == {"wall_s": 1.0}
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-500:]


def test_reproduce_status_of_a_fresh_directory(tmp_path):
    """--status reads a run's files only: for an empty --out every stage is at 0 generations."""
    cmd = [sys.executable, "-m", "evolution.cli", "reproduce", "--quick", "--out", str(tmp_path), "--status"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "0% of the planned work" in r.stdout and "not yet written" in r.stdout
    assert not list(tmp_path.iterdir())  # nothing created


def test_reproduce_parts_split_the_plan():
    """--part land and --part water plan disjoint run directories that together are the whole plan."""
    from evolution.reproduce import plan

    whole, land, water = (plan("D", quick=True, part=p) for p in (None, "land", "water"))
    assert {d for _, d, _, _ in land}.isdisjoint(d for _, d, _, _ in water)
    assert sorted(land + water) == sorted(whole)
    assert all("swim" in d or "water" in d for _, d, _, _ in water)

