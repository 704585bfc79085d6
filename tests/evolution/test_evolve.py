"""A tiny evolution end to end: files, determinism, and an exact resume after SIGKILL."""

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from evolution.config import ConfigError, EvolveConfig, load_config
from evolution.run import evolve
from evolution.tasks import get_task

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TINY = dict(task="stand-up", population=6, generations=3, hidden=(4,))


def _log(path):
    with open(path) as f:
        return [{k: v for k, v in json.loads(line).items() if k != "elapsed_s"} for line in f if line.strip()]


def test_tiny_evolution_writes_its_files_and_is_deterministic(tmp_path):
    """Three generations of six on stand-up write config, log (one line per generation with the required
    keys), checkpoint, best and summary; the same seed gives the identical log; best never gets worse;
    with arch unset, config.toml and the summary name the backend it ran on."""
    import tiphys

    cfg = EvolveConfig(**TINY)
    s1 = evolve(cfg, str(tmp_path / "a"))
    evolve(cfg, str(tmp_path / "b"))
    for f in ("config.toml", "log.jsonl", "checkpoint.npz", "best.npz", "summary.json"):
        assert (tmp_path / "a" / f).exists()
    log = _log(tmp_path / "a" / "log.jsonl")
    assert [m["generation"] for m in log] == [1, 2, 3]
    assert all(set(m) >= {"generation", "best", "mean", "evaluations"} for m in log)
    assert log == _log(tmp_path / "b" / "log.jsonl")
    assert all(b["best"] <= a["best"] for a, b in zip(log, log[1:]))
    assert set(s1) >= {"success_rate", "wall_s", "dog_steps_per_s", "evaluation_conditions"}
    assert s1["arch"] == tiphys.runtime.backend.current_arch()
    assert f'arch = "{s1["arch"]}"' in (tmp_path / "a" / "config.toml").read_text()
    best = np.load(tmp_path / "a" / "best.npz")
    assert best["genome"].shape == (4 * 35 + 4 + 4 * 20 + 20,) and str(best["task"]) == "stand-up"


def test_resume_after_sigkill_equals_the_uninterrupted_run(tmp_path):
    """A run killed with SIGKILL right after generation 2 and resumed ends with the same log and best
    genome as a run that was never interrupted."""
    script = (
        "import os, signal, tiphys\n"
        "from evolution.config import EvolveConfig\n"
        "from evolution.run import evolve\n"
        "tiphys.init('cpu')\n"
        f"cfg = EvolveConfig(**{TINY!r})\n"
        "def kill(m):\n"
        "    if m['generation'] == 2:\n"
        "        os.kill(os.getpid(), signal.SIGKILL)\n"
        f"evolve(cfg, {str(tmp_path / 'k')!r}, progress=kill)\n")
    r = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == -9
    assert len(_log(tmp_path / "k" / "log.jsonl")) == 2
    evolve(EvolveConfig(**TINY), str(tmp_path / "k"), resume=True)
    evolve(EvolveConfig(**TINY), str(tmp_path / "u"))
    assert _log(tmp_path / "k" / "log.jsonl") == _log(tmp_path / "u" / "log.jsonl")
    np.testing.assert_array_equal(np.load(tmp_path / "k" / "best.npz")["genome"],
                                  np.load(tmp_path / "u" / "best.npz")["genome"])


def test_config_rejects_unknown_keys(tmp_path):
    """A TOML config with an unknown key is an error that names the key and the file."""
    p = tmp_path / "c.toml"
    p.write_text('task = "walk"\npopulaton = 10\n')
    with pytest.raises(ConfigError, match="populaton"):
        load_config(str(p))
    p.write_text('task = "walk"\npopulation = 10\nhidden = [8, 8]\n')
    c = load_config(str(p), seed=3)
    assert c.population == 10 and c.hidden == (8, 8) and c.seed == 3 and c.task == "walk"


def test_config_arch_is_checked(tmp_path):
    """A config's arch must be a tiphys backend (an error naming the file otherwise), and evolving
    with an arch other than the running backend is refused before any file is written (the record
    would name a backend the run did not use); unset, it becomes the running one."""
    import tiphys
    from evolution.run import on_backend

    p = tmp_path / "c.toml"
    p.write_text('arch = "tpu"\n')
    with pytest.raises(ConfigError, match=r"c\.toml: arch must be one of cpu, gpu, cuda, vulkan, not 'tpu'"):
        load_config(str(p))
    running = tiphys.runtime.backend.current_arch()
    assert on_backend(EvolveConfig(**TINY)).arch == running
    other = "cuda" if running != "cuda" else "cpu"
    with pytest.raises(ConfigError, match=f"asks for arch '{other}' but tiphys already runs on '{running}'"):
        evolve(EvolveConfig(**TINY, arch=other), str(tmp_path / "x"))
    assert not (tmp_path / "x").exists()


def test_config_arch_gpu_means_either_gpu_backend(monkeypatch):
    """arch = "gpu" is satisfied by CUDA or Vulkan running, whichever tiphys.init was asked for, and by
    the CPU only where tiphys.init("gpu") fell back to it."""
    import tiphys
    from evolution.run import on_backend

    for running, asked, ok in [("cuda", "cuda", True), ("vulkan", "vulkan", True), ("cpu", "gpu", True),
                               ("cpu", "cpu", False)]:
        monkeypatch.setattr(tiphys.runtime.backend, "current_arch", lambda r=running: r)
        monkeypatch.setattr(tiphys.runtime.backend, "requested_arch", lambda a=asked: a)
        if ok:
            assert on_backend(EvolveConfig(**TINY, arch="gpu")).arch == "gpu"
        else:
            with pytest.raises(ConfigError, match="asks for arch 'gpu'"):
                on_backend(EvolveConfig(**TINY, arch="gpu"))


def test_cli_errors_are_one_line(tmp_path):
    """Bad input to `dogevo evolve` (unknown task) is one line on stderr and exit status 2."""
    r = subprocess.run([sys.executable, "-m", "evolution.cli", "evolve", "fly", "--out", str(tmp_path / "x")],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "unknown task 'fly'" in r.stderr and "Traceback" not in r.stderr



def test_eval_command_prints_one_json_object(tmp_path):
    """`dogevo eval RUN --json` prints exactly one JSON object with the outcome keys; `--light X,Y`
    evaluates one light placed relative to the start; an unknown behaviour is a one-line error."""
    evolve(EvolveConfig(**{**TINY, "generations": 1}), str(tmp_path / "r"))
    for extra in ([], ["--light", "1.0,0.5"]):
        r = subprocess.run([sys.executable, "-m", "evolution.cli", "eval", str(tmp_path / "r"), "--json", *extra],
                           cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        d = json.loads(r.stdout)
        assert set(d) >= {"success", "fell", "duration_s", "final_distance", "min_distance", "distance",
                          "heading_change_deg", "afloat", "stood", "time_to_stand_s"}
        assert len(d["conditions"]) == (1 if extra else len(get_task("stand-up").evaluate))
    bad = subprocess.run([sys.executable, "-m", "evolution.cli", "eval", "no-such-thing", "--json"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and bad.stdout == "" and "no-such-thing" in bad.stderr


def test_eval_repeats_redraw_the_start_jitter(tmp_path, capsys):
    """`--repeats 3`: each evaluation condition three times, the first time exactly as without
    --repeats (same seed, same outcome), then with its jitter drawn again (other outcomes), and a
    success rate per condition over its three starts; --repeats 0 is a one-line error, exit 2."""
    from evolution.cli import main

    evolve(EvolveConfig(**{**TINY, "generations": 1}), str(tmp_path / "r"))

    def run(*extra):
        code = main(["eval", str(tmp_path / "r"), "--json", *extra])
        out = capsys.readouterr()
        return code, out

    once, three = json.loads(run()[1].out), json.loads(run("--repeats", "3")[1].out)
    n = len(get_task("stand-up").evaluate)
    assert len(three["conditions"]) == 3 * n and three["repeats"] == 3 and len(three["success_by_condition"]) == n
    assert three["conditions"][:n] == once["conditions"]
    assert three["conditions"][n]["final_distance"] != once["conditions"][0]["final_distance"]
    ok = np.array([c["success"] for c in three["conditions"]], float).reshape(3, n).mean(axis=0)
    assert three["success_by_condition"] == pytest.approx(ok)
    code, out = run("--repeats", "0")
    assert code == 2 and "--repeats must be at least 1" in out.err and out.err.count("\n") == 1


def test_a_run_can_start_from_another_behaviour(tmp_path):
    """init = a run directory centres the first population on that run's best genome; a controller
    of another size or interface is a one-line error naming both."""
    from evolution.run import start_genome

    evolve(EvolveConfig(**{**TINY, "generations": 1}), str(tmp_path / "r"))
    best = np.load(tmp_path / "r" / "best.npz")["genome"]
    cfg = EvolveConfig(**{**TINY, "init": str(tmp_path / "r")})
    assert np.array_equal(start_genome(cfg, len(best)), best)
    with pytest.raises(ValueError, match=r"hidden layers \(4,\), this run \(8,\)"):
        start_genome(EvolveConfig(**{**TINY, "hidden": (8,), "init": str(tmp_path / "r")}), 0)
    with pytest.raises(ValueError, match="interface is 'extended', this run's 'report'"):
        start_genome(EvolveConfig(**{**TINY, "interface": "report", "init": str(tmp_path / "r")}), 0)
    with pytest.raises(ValueError, match="neither a run directory"):
        start_genome(EvolveConfig(**{**TINY, "init": str(tmp_path / "nothing")}), 0)


def test_init_output_scale_scales_the_output_layer_only(tmp_path):
    """init_output_scale s multiplies the starting genome's last layer (weights and biases) by s and
    leaves the layers before it as they are; the network's output pre-activations scale by s; a
    scale outside (0, 2] is a one-line configuration error."""
    from dog.controller import ControllerSpec
    from evolution.config import ConfigError
    from evolution.run import start_genome

    evolve(EvolveConfig(**{**TINY, "generations": 1}), str(tmp_path / "r"))
    best = np.load(tmp_path / "r" / "best.npz")["genome"]
    half = start_genome(EvolveConfig(**{**TINY, "init": str(tmp_path / "r"), "init_output_scale": 0.5}), len(best))
    (W1, b1), (W2, b2) = ControllerSpec(hidden=TINY["hidden"]).unpack(best)
    (V1, c1), (V2, c2) = ControllerSpec(hidden=TINY["hidden"]).unpack(half)
    assert np.array_equal(V1, W1) and np.array_equal(c1, b1)
    assert np.array_equal(V2, 0.5 * W2) and np.array_equal(c2, 0.5 * b2)
    with pytest.raises(ConfigError, match="init_output_scale must be in"):
        EvolveConfig(**{**TINY, "init_output_scale": 0.0})


def test_eval_and_compose_on_drawn_starts_give_a_rate_with_its_interval(capsys):
    """`dogevo eval NAME --starts 4 --json` and `dogevo compose NAME --starts 2 --json` print one JSON
    object: the success rate of the drawn starts (equal to the share of their outcomes that
    succeeded), its Wilson interval around it, and each start with its outcome; the same --seed
    gives the same starts, another seed others; --starts 0 is a one-line error, exit 2."""
    from evolution.cli import main

    def run(*args):
        code = main(list(args))
        out = capsys.readouterr()
        return code, out

    code, out = run("eval", "walk", "--starts", "4", "--json")
    assert code == 0, out.err
    d = json.loads(out.out)
    assert d["starts"] == 4 and len(d["outcomes"]) == 4
    assert d["success_rate"] == np.mean([o["success"] for o in d["outcomes"]])
    assert d["success_ci"][0] <= d["success_rate"] <= d["success_ci"][1]
    again = json.loads(run("eval", "walk", "--starts", "4", "--json")[1].out)
    other = json.loads(run("eval", "walk", "--starts", "4", "--seed", "5", "--json")[1].out)
    assert again == d and other["outcomes"][0]["start"] != d["outcomes"][0]["start"]
    code, out = run("compose", "water", "--starts", "2", "--json")
    c = json.loads(out.out)
    assert code == 0 and c["starts"] == 2 and all(o["behaviours"] for o in c["outcomes"])
    code, out = run("eval", "walk", "--starts", "0")
    assert code == 2 and "--starts must be at least 1" in out.err and out.err.count("\n") == 1


def test_drawn_training_starts_and_validation_selection_resume_exactly(tmp_path):
    """With train_starts = 2 every generation trains on its own fresh draw (the fitness of the same
    genome differs between generations' draws), the same seed gives the same log, and with
    validation_starts = 3 best.npz is the candidate that does best on validation starts, which the
    summary names; a run stopped after generation 2 and resumed ends with the same log and best."""
    from evolution.evaluate import build_evaluator

    cfg = EvolveConfig(**{**TINY, "train_starts": 2, "validation_starts": 3, "candidates": 2})
    ev = build_evaluator(cfg, 1)
    g = np.zeros((1, ev.spec.genome_length))
    assert ev.evaluate(g, generation=0) != ev.evaluate(g, generation=1)
    assert ev.evaluate(g, generation=0) == ev.evaluate(g, generation=0)
    s = evolve(cfg, str(tmp_path / "a"))
    val = s["validation"]
    assert val["starts"] == 3 and val["chosen"] in [c["what"] for c in val["candidates"]]
    assert len(val["candidates"]) == 3  # the best seen and the last two generations' bests
    chosen = next(c for c in val["candidates"] if c["what"] == val["chosen"])
    assert chosen["success_rate"] == max(c["success_rate"] for c in val["candidates"])
    evolve(replace(cfg, generations=2), str(tmp_path / "b"))
    evolve(cfg, str(tmp_path / "b"), resume=True)
    assert _log(tmp_path / "a" / "log.jsonl") == _log(tmp_path / "b" / "log.jsonl")
    a, b = np.load(tmp_path / "a" / "best.npz"), np.load(tmp_path / "b" / "best.npz")
    assert np.array_equal(a["genome"], b["genome"])


def test_validation_also_weighs_the_cma_mean_and_resumes_exactly(tmp_path):
    """With CMA-ES, the candidates for validation are each kept generation's best and the search
    distribution's centre after it (Optimizer.center, the mean); a run stopped after generation 2
    and resumed keeps the same candidates and ends with the same log and best."""
    pytest.importorskip("cma")
    cfg = EvolveConfig(**{**TINY, "optimizer": "cma", "cma_diagonal": True, "train_starts": 2,
                          "validation_starts": 2, "candidates": 2})
    s = evolve(cfg, str(tmp_path / "a"))
    whats = [c["what"] for c in s["validation"]["candidates"]]
    assert whats == ["best seen", "generation 2", "centre after 2", "generation 3", "centre after 3"]
    evolve(replace(cfg, generations=2), str(tmp_path / "b"))
    b = evolve(cfg, str(tmp_path / "b"), resume=True)
    assert b["validation"] == s["validation"]
    assert _log(tmp_path / "a" / "log.jsonl") == _log(tmp_path / "b" / "log.jsonl")
    za, zb = np.load(tmp_path / "a" / "candidates.npz"), np.load(tmp_path / "b" / "candidates.npz")
    assert all(np.array_equal(za[k], zb[k], equal_nan=k == "fitness") for k in za.files)


def test_early_stop_checks_on_validation_and_stops_once_met(tmp_path):
    """With stop_success, every stop_every generations the candidates are selected on the validation
    starts: checks that are not met change nothing of the run (the log equals a run without them, a
    run stopped and resumed repeats the same checks), and a check met on the selection's starts and
    confirmed on as many others ends the run there with the chosen genome as best.npz, the summary
    saying so; stop_success without validation starts is a one-line error."""
    base = EvolveConfig(**{**TINY, "train_starts": 2, "validation_starts": 2, "candidates": 2, "generations": 4})
    checked = replace(base, stop_success=1.0, stop_every=1)  # the tiny stand-up never stands: never met
    evolve(base, str(tmp_path / "plain"))
    s = evolve(checked, str(tmp_path / "a"))
    assert s["generations"] == 4 and "stopped_early" not in s
    assert _log(tmp_path / "a" / "log.jsonl") == _log(tmp_path / "plain" / "log.jsonl")
    checks = [json.loads(x) for x in (tmp_path / "a" / "checks.jsonl").read_text().splitlines()]
    assert [c["generation"] for c in checks] == [1, 2, 3] and not any(c["stop"] for c in checks)
    evolve(replace(checked, generations=2), str(tmp_path / "b"))
    evolve(checked, str(tmp_path / "b"), resume=True)
    assert (tmp_path / "b" / "checks.jsonl").read_text() == (tmp_path / "a" / "checks.jsonl").read_text()
    # the shipped stand succeeds on one of these two validation starts in a 0.5 s episode: met at once
    stand = EvolveConfig(task="stand", population=6, generations=4, init="stand", episode_s=0.5, train_starts=2,
                         validation_starts=2, candidates=2, stop_success=0.5, stop_every=1, sigma0=0.01)
    s = evolve(stand, str(tmp_path / "stand"))
    assert s["stopped_early"] and s["generations"] == 1 and s["validation"]["success_rate"] >= 0.5
    assert s["validation"]["confirmed"] >= 0.5 and "confirmed" not in checks[0]
    assert float(np.load(tmp_path / "stand" / "best.npz")["value"]) == s["validation"]["fitness"]
    assert len(_log(tmp_path / "stand" / "log.jsonl")) == 1
    with pytest.raises(ConfigError, match="stop_success needs validation_starts"):
        EvolveConfig(**{**TINY, "stop_success": 0.9})


def test_selection_runs_on_its_own_episode_length(tmp_path):
    """With select_episode_s the candidates are judged on validation episodes of that length, not
    the training one: the chosen genome's reported validation fitness is its mean over the
    validation starts at that length (and differs from the training length's); zero or a negative
    length is a config error."""
    from evolution.evaluate import build_evaluator, run_task
    from evolution.starts import draw

    cfg = EvolveConfig(**{**TINY, "train_starts": 2, "validation_starts": 2, "candidates": 1,
                          "select_episode_s": 0.3})
    s = evolve(cfg, str(tmp_path / "a"))
    best = np.load(tmp_path / "a" / "best.npz")["genome"][None]

    def mean_fitness(episode_s):
        c = replace(cfg, episode_s=episode_s)
        conds = draw(run_task(c), 2, cfg.seed, "validation")
        return np.mean([o["fitness"] for o in build_evaluator(c, 1, conditions=conds).outcomes(best)])

    assert s["validation"]["fitness"] == pytest.approx(mean_fitness(0.3), rel=1e-12)
    assert s["validation"]["fitness"] != pytest.approx(mean_fitness(cfg.episode_s), rel=1e-3)
    with pytest.raises(ConfigError, match="select_episode_s must be positive"):
        EvolveConfig(**{**TINY, "select_episode_s": 0.0})


def test_the_recipes_early_stop_goes_with_its_validation_starts():
    """A task's recipe stops early on validation starts; a configuration that turns them off turns
    the stop off with them, and one that asks for both keeps both."""
    assert load_config(None, task="stand").stop_success == 0.95
    assert load_config(None, task="stand", validation_starts=0).stop_success == 0.0
    assert load_config(None, task="stand", validation_starts=8, stop_success=0.5).stop_success == 0.5


def test_resume_continues_the_run_as_configured(tmp_path, capsys):
    """`--resume` without repeating the options continues the run as its config.toml says (here
    population 6, hidden 4), `--generations` extends it, config.toml is never rewritten, and an
    option that contradicts the saved run is a one-line error naming both values, exit 2."""
    from evolution.cli import main

    conf = tmp_path / "tiny.toml"
    conf.write_text('hidden = [4]\nepisode_s = 0.1\ninit = "neutral"\ntrain_starts = 0\nvalidation_starts = 0\n')
    d = str(tmp_path / "r")
    assert main(["evolve", "walk", "--population", "6", "--generations", "1", "--config", str(conf),
                 "--out", d]) == 0
    saved = (tmp_path / "r" / "config.toml").read_bytes()
    assert main(["evolve", "walk", "--generations", "2", "--out", d, "--resume"]) == 0
    assert len(_log(tmp_path / "r" / "log.jsonl")) == 2
    assert (tmp_path / "r" / "config.toml").read_bytes() == saved
    capsys.readouterr()
    assert main(["evolve", "walk", "--population", "8", "--generations", "3", "--out", d, "--resume"]) == 2
    err = capsys.readouterr().err
    assert "population = 6" in err and "population = 8" in err and err.count("\n") == 1
    assert (tmp_path / "r" / "config.toml").read_bytes() == saved


def test_a_nan_or_misfit_genome_is_named_in_one_line(tmp_path, capsys):
    """A behaviour file whose genome holds NaN is refused as such, and one of the wrong length as
    not fitting its controller (with both lengths): one line naming the file, exit 2."""
    from evolution.behaviours import behaviour_path
    from evolution.cli import main

    with np.load(behaviour_path("walk")) as z:
        fields = {k: z[k] for k in z.files}
    for name, genome, words in (("nan", np.full_like(fields["genome"], np.nan), "NaN"),
                                ("short", fields["genome"][:10], "does not fit")):
        path = tmp_path / f"{name}.npz"
        np.savez(path, **{**fields, "genome": genome})
        assert main(["eval", str(path), "--starts", "2"]) == 2
        err = capsys.readouterr().err
        assert words in err and str(path) in err and err.count("\n") == 1


def test_config_toml_round_trips(tmp_path):
    """A configuration written by to_toml (booleans, tuples, unset fields) loads back equal."""
    cfg = EvolveConfig(task="walk", hidden=(8, 4), f1_stood_ramp=True, cma_diagonal=False, train_starts=16,
                       train_postures=("stand", "lean-right"))
    path = tmp_path / "c.toml"
    path.write_text(cfg.to_toml())
    assert load_config(str(path)) == replace(cfg, f1_tilt_weight=get_task("walk").f1_tilt_weight,
                                             f3_head_penalty=get_task("walk").f3_head_penalty)


def test_an_evolution_can_step_at_another_timestep():
    """timestep = 0.004 builds the evolution's worlds at 4 ms (5 physics steps per 20 ms control
    period instead of 10); a timestep outside (0, 10 ms] is a ConfigError."""
    from evolution.evaluate import build_evaluator

    ev = build_evaluator(EvolveConfig(**{**TINY, "timestep": 0.004}), 1)
    assert ev.worlds.model.timestep == 0.004 and ev.worlds.physics_per_control == 5
    with pytest.raises(ConfigError, match="timestep"):
        EvolveConfig(timestep=0.05)


def test_train_postures_draw_the_training_starts_only(tmp_path):
    """``train_postures`` draws every generation's training starts from those postures (and their
    redraws too), while the validation starts keep the task's own; an unknown posture is a one-line
    ConfigError that names it, and so is a bare string."""
    from evolution.evaluate import build_evaluator, run_task
    from evolution.starts import draw

    cfg = EvolveConfig(task="stand-up", train_starts=12, train_postures=("stand", "lean-right"), hidden=(4,))
    ev = build_evaluator(cfg, 1)
    assert {c.posture for c in ev.conds} == {"stand", "lean-right"}
    redrawn = draw(ev.task, 12, cfg.seed, "train", generation=3)
    assert {c.posture for c in redrawn} <= {"stand", "lean-right"}
    assert {c.posture for c in draw(run_task(cfg), 12, cfg.seed, "validation")} == {"lie-right"}
    with pytest.raises(ConfigError, match="'sitting'"):
        EvolveConfig(train_postures=("stand", "sitting"))
    p = tmp_path / "c.toml"
    p.write_text('task = "stand-up"\ntrain_postures = "stand"\n')
    with pytest.raises(ConfigError, match="list of posture names"):
        load_config(str(p))


def test_f1_bonus_thresholds_out_of_range_are_a_config_error():
    """A stood-bonus tilt threshold outside [0, 2] (the tilt sum's range) or a negative height is a
    one-line ConfigError naming the option."""
    for bad in ({"f1_bonus_tilt": 2.5}, {"f1_bonus_tilt": -0.1}, {"f1_bonus_height": -0.2}):
        with pytest.raises(ConfigError, match="f1_bonus_tilt must be in"):
            EvolveConfig(**bad)


def test_motor_strength_scales_the_servos_in_training_selection_and_measurement(tmp_path):
    """``motor_strength`` 1.5 makes every training, validation and named start's servo factor 1.5
    times the same start's for the dog's own body, and the run's best.npz loads with it (a behaviour
    file without it loads with the dog's own servos); outside (0, 4] it is a one-line ConfigError."""
    from evolution.behaviours import load_behaviour
    from evolution.evaluate import build_evaluator, run_task
    from evolution.run import save_best
    from evolution.starts import draw

    base, strong = EvolveConfig(task="stand-up", train_starts=6), EvolveConfig(task="stand-up", train_starts=6,
                                                                                 motor_strength=1.5)

    def factors(conds):
        return np.array([c.motor_strength for c in conds])

    np.testing.assert_allclose(factors(build_evaluator(strong, 1).conds), 1.5 * factors(build_evaluator(base, 1).conds))
    for cfg_draw in (lambda c: draw(run_task(c), 8, 0, "validation"), lambda c: run_task(c).evaluate):
        np.testing.assert_allclose(factors(cfg_draw(strong)), 1.5 * factors(cfg_draw(base)))
    from dog.controller import ControllerSpec

    genome = np.zeros(ControllerSpec(hidden=strong.hidden).genome_length)
    save_best(str(tmp_path / "best.npz"), strong, genome, 0.0)
    assert load_behaviour(str(tmp_path / "best.npz"))[0].starts.servo_strength == 1.5
    assert "motor_strength" not in np.load(os.path.join(ROOT, "evolution", "behaviours", "stand.npz")).files
    assert load_behaviour("stand")[0].starts.servo_strength == 1.0
    for bad in (0.0, 5.0):
        with pytest.raises(ConfigError, match="motor_strength must be in"):
            EvolveConfig(motor_strength=bad)


def test_cpg_feedback_reaches_the_worlds_and_the_behaviour_file(tmp_path):
    """``cpg_feedback`` 1 sets the training worlds' CPG load feedback to 1 and changes the walk of the
    same genome (its fitness differs from the feedback-free run's); best.npz records it and loads with
    it (a behaviour file without it loads with the report's CPG, no feedback); outside [0, 1] it is a
    one-line ConfigError."""
    from dog.controller import ControllerSpec, neutral_genome
    from evolution.behaviours import load_behaviour
    from evolution.evaluate import build_evaluator
    from evolution.run import save_best

    off, on = (EvolveConfig(task="walk", train_starts=2, episode_s=1.0, cpg_feedback=fb) for fb in (0.0, 1.0))
    genome = neutral_genome(ControllerSpec(hidden=on.hidden))[None]
    ev_off, ev_on = build_evaluator(off, 1), build_evaluator(on, 1)
    assert (ev_off.worlds.cpg_params.feedback, ev_on.worlds.cpg_params.feedback) == (0.0, 1.0)
    assert ev_off.evaluate(genome)[0] != ev_on.evaluate(genome)[0]
    save_best(str(tmp_path / "best.npz"), on, genome[0], 0.0)
    assert load_behaviour(str(tmp_path / "best.npz"))[0].cpg_feedback == 1.0
    assert load_behaviour("walk")[0].cpg_feedback == 0.0
    for bad in (-0.1, 1.5):
        with pytest.raises(ConfigError, match="cpg_feedback must be in"):
            EvolveConfig(cpg_feedback=bad)


def test_report_interface_runs_end_to_end_and_loads_with_its_controller(tmp_path):
    """``interface = "report"`` evolves the report's smaller network (569 genes for 16 hidden units)
    from its own neutral genome, its best.npz loads with that interface, and an unknown interface is
    a one-line ConfigError."""
    from evolution.behaviours import load_behaviour
    from evolution.run import evolve

    cfg = EvolveConfig(task="stand", population=4, generations=1, episode_s=0.2, interface="report")
    evolve(cfg, str(tmp_path / "run"))
    task, spec, genome = load_behaviour(str(tmp_path / "run"))
    assert spec.interface == "report" and genome.shape == (569,)
    assert load_behaviour("stand")[1].interface == "extended"
    with pytest.raises(ConfigError, match="interface must be one of"):
        EvolveConfig(interface="mujoco")
