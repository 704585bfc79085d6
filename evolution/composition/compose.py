"""Running a composition (``spec.Composition``, docs in evolution/composition/spec.py) on the device:
evolved controllers switched per world by rules on sensed conditions or by an evolved arbiter,
batched with the kernels of ``evolution.composition.kernels``.
"""


from __future__ import annotations

from dataclasses import replace

import numpy as np
import taichi as ti

from tiphys.runtime import hostmem
from tiphys.runtime.launch import BoundKernel

from ..behaviours import load_behaviour
from ..evaluate import Evaluator, outcome, pad_batch
from ..kernels import A_FIT
from .arbiter_net import ArbiterSpec, load_arbiter
from .kernels import (
    MAX_CLAUSES,
    RI_BEHAVIOUR,
    RI_CLAUSES,
    RI_N,
    RI_N_COLS,
    RI_N_ENTER,
    kernel_arbitrate,
    kernel_arbitrate_net,
    kernel_blend,
)
from .spec import (  # noqa: F401  (the composition's names, for those who import them from here)
    QUANTITIES,
    SHIPPED,
    Composition,
    CompositionError,
    Rule,
    TuneRecipe,
    TuneStage,
    composition_manifest,
    load_composition,
    shipped_compositions,
)


class Composer:
    """Runs a composition on its conditions (or others) as worlds of one batch; ``hooks`` for Evaluator.run.

    ``candidates`` > 1 runs that many variants side by side, each on every condition (worlds:
    candidate-major), for evolving part of the composition: ``evolving = "arbiter"`` (a small network
    per world chooses the behaviour instead of the rules; also used when ``comp.arbiter`` names an
    evolved one) or the name of one of its behaviours (that behaviour's genome differs per candidate,
    the others stay as shipped: the behaviour is tuned to the states the sequence hands it)."""

    def __init__(self, comp: Composition, conditions=None, candidates: int = 1, evolving: str = "",
                 worlds_options: dict | None = None):
        self.comp = comp
        loaded = [load_behaviour(src) for _, src in comp.behaviours]
        specs = {s for _, s, _ in loaded}
        if len(specs) != 1:
            raise CompositionError(f"composition {comp.name}: its behaviours' controllers differ "
                                   f"{sorted(map(str, specs))}")
        for (name, _), (task, _, _) in zip(comp.behaviours, loaded):
            if task.env != comp.env:
                raise CompositionError(f"composition {comp.name}: behaviour {name} was evolved for {task.env}, "
                                       f"the composition runs on {comp.env}")
        gaits = {task.gait for task, _, _ in loaded}
        if len(gaits) != 1:  # one CPG coupling per batch: the CPG state carries over between behaviours
            raise CompositionError(f"composition {comp.name}: its behaviours use different gaits {sorted(gaits)}")
        feedback = {task.cpg_feedback for task, _, _ in loaded}
        if len(feedback) != 1:  # likewise one CPG load feedback per batch
            raise CompositionError(f"composition {comp.name}: its behaviours use different CPG load feedback "
                                   f"{sorted(feedback)}")
        self.spec = loaded[0][1]
        self.names = [b[0] for b in comp.behaviours]
        self.task = replace(comp.task(gaits.pop()), cpg_feedback=feedback.pop())
        self.conditions = tuple(conditions) if conditions is not None else comp.conditions
        self.candidates = int(candidates)
        if evolving and evolving != "arbiter" and evolving not in self.names:
            raise CompositionError(f"composition {comp.name}: no behaviour {evolving!r} to evolve (its behaviours: "
                                   f"{', '.join(self.names)})")
        self.evolving = evolving
        self.ev = Evaluator(self.task, self.candidates, self.spec, conditions=self.conditions,
                            worlds_options=worlds_options,
                            **({"f1_stood_bonus": comp.stood_bonus, "f1_calm_spin": comp.calm_spin,
                                  "f1_bonus_tilt": comp.bonus_tilt, "f1_bonus_height": comp.bonus_height,
                                  "f1_bonus_posture": comp.bonus_posture}
                               if self.task.fitness == "F1" else {"f2_stood_bonus": comp.stood_bonus}))
        W = self.ev.worlds.n_worlds
        real = self.ev.worlds.device_arrays()["genome"].dtype
        self.genomes = np.array([g for _, _, g in loaded])  # (n_behaviours, genome_length) as loaded
        self.bank = hostmem.new(real, (W, len(loaded), self.spec.genome_length))
        hostmem.from_numpy(self.bank, np.broadcast_to(self.genomes, self.bank.shape).astype(self.ev.worlds.np_dtype))
        ri = np.zeros((max(len(comp.rules), 1), RI_N_COLS), np.int32)
        rf = np.zeros((max(len(comp.rules), 1), 2 * MAX_CLAUSES), self.ev.worlds.np_dtype)
        for k, r in enumerate(comp.rules):
            ri[k, RI_BEHAVIOUR], ri[k, RI_N], ri[k, RI_N_ENTER] = self.names.index(r.use), len(r.clauses), len(r.enter)
            for c, (q, op, v) in enumerate(r.clauses + r.enter):
                ri[k, RI_CLAUSES + 2 * c], ri[k, RI_CLAUSES + 2 * c + 1], rf[k, c] = QUANTITIES[q], int(op == ">"), v
        if not comp.rules:  # a rule that never matches (no clauses would always match): time < -1
            ri[0, RI_BEHAVIOUR], ri[0, RI_N], ri[0, RI_CLAUSES] = self.names.index(comp.default), 1, QUANTITIES["time"]
            rf[0, 0] = -1.0
        self.rule_i, self.rule_f = hostmem.new(ti.i32, ri.shape), hostmem.new(real, rf.shape)
        hostmem.from_numpy(self.rule_i, ri)
        hostmem.from_numpy(self.rule_f, rf)
        self.active = hostmem.new(ti.i32, (W,))
        self.t_switch = hostmem.new(real, (W,))
        nu = self.ev.worlds.model.nu
        self.ctrl_hold = hostmem.new(real, (W, nu))
        self.default = self.names.index(comp.default)
        self.history = []  # per control period: active behaviour per world (filled by run)
        self.arbiter = None  # evolution.arbiter.ArbiterSpec while arbiters drive the choice
        self._arbitrate = self._blend = None  # BoundKernels, made at the first run (start)
        if comp.arbiter or evolving == "arbiter":
            self.arbiter = ArbiterSpec(len(self.names))
            self.arb = hostmem.new(real, (W, self.arbiter.genome_length))
            if comp.arbiter:
                spec, g = load_arbiter(comp.arbiter)
                if spec != self.arbiter:
                    raise CompositionError(f"composition {comp.name}: arbiter {comp.arbiter} is for {spec}, "
                                           f"the composition needs {self.arbiter}")
                self.set_arbiters(g[None])

    def _per_world(self, genomes) -> np.ndarray:
        """(W, len) rows: candidate k's on its conditions' worlds; missing candidates repeat the first."""
        G = np.asarray(genomes, float)
        if len(G) > self.candidates:
            raise ValueError(f"composition {self.comp.name}: {len(G)} candidates, built for {self.candidates}")
        return np.repeat(pad_batch(G, self.candidates), len(self.conditions), axis=0)

    def set_arbiters(self, genomes) -> None:
        """(n, arbiter genome_length) arbiter weights, n <= candidates; each runs on every condition."""
        hostmem.from_numpy(self.arb, self._per_world(genomes).astype(self.ev.worlds.np_dtype))

    def set_variants(self, genomes) -> None:
        """(n, genome_length) genomes of the behaviour being evolved, n <= candidates; each runs on
        every condition, the other behaviours as loaded."""
        bank = np.array(np.broadcast_to(self.genomes, self.bank.shape))
        bank[:, self.names.index(self.evolving)] = self._per_world(genomes)
        hostmem.from_numpy(self.bank, bank.astype(self.ev.worlds.np_dtype))

    # hooks for Evaluator.run
    def start(self, ev):
        hostmem.from_numpy(self.active, np.full(self.active.shape, -1, np.int32))
        ev.worlds.sense()
        self.history = []
        if self._arbitrate is None:  # the arrays are fixed from construction on: bind them once
            w, d = ev.worlds, ev.worlds.sim.device_arrays()
            a = w.device_arrays()
            tail = (a["sens"], d["qvel"], self.bank, self.active, self.t_switch, d["ctrl"], self.ctrl_hold,
                    a["genome"])
            if self.arbiter is not None:
                self._arbitrate = BoundKernel(kernel_arbitrate_net, (*self._arbitrate_scalars(w.time), self.arb, *tail))
            else:
                self._arbitrate = BoundKernel(kernel_arbitrate, (*self._arbitrate_scalars(w.time), self.rule_i,
                                                                 self.rule_f, *tail))
            self._blend = BoundKernel(kernel_blend, (w.time, self.comp.blend_s, self.t_switch, self.ctrl_hold,
                                                     d["ctrl"]))

    def _arbitrate_scalars(self, t) -> tuple:
        """The leading scalar arguments of the arbitration kernel at time t."""
        if self.arbiter is not None:
            return t, self.comp.dwell_s, self.comp.duration_s, len(self.names), self.arbiter.hidden
        return t, self.comp.dwell_s, self.default

    def before(self, ev):
        self._arbitrate(*self._arbitrate_scalars(ev.worlds.time))
        self.history.append(hostmem.to_numpy(self.active))

    def after_control(self, worlds):
        self._blend(worlds.time, self.comp.blend_s)

    def fitness(self, candidates) -> np.ndarray:
        """(n,) the composition task's fitness (minimisation form; F2 on land, F3 in water), each
        candidate's (arbiter's or behaviour genome's, see ``evolving``) mean over the conditions;
        NaN where a world diverged."""
        n = len(candidates)
        if self.evolving == "arbiter":
            self.set_arbiters(candidates)
        elif self.evolving:
            self.set_variants(candidates)
        else:
            raise CompositionError(f"composition {self.comp.name}: nothing is being evolved")
        acc = self.ev.run(np.zeros((n, self.spec.genome_length)), hooks=self)
        failed = self.ev.worlds.sim.failed()[: n * len(self.conditions)]
        fit = acc[:, A_FIT]
        if self.comp.success_bonus:  # off each start that meets the criteria: rank by successes, then the fitness
            ok = [m["success"] for m in self._outcomes(acc, failed)]
            fit = fit - self.comp.success_bonus * np.asarray(ok, float)
        return np.where(failed, np.nan, fit).reshape(n, -1).mean(axis=1)

    def _outcomes(self, acc, failed) -> list:
        """The outcome metrics (evaluate.outcome) of the first len(acc) worlds, just run."""
        ev = self.ev
        q = ev.worlds.sim.qpos()
        return [outcome(self.task, acc[w], ev.start_q[w], q[w], failed[w]) for w in range(len(acc))]

    def set_conditions(self, conditions) -> None:
        """Refill the starts (as many as the composer was built for): a fresh draw per generation."""
        self.ev.set_conditions(conditions)
        self.conditions = tuple(conditions)

    def run(self, on_step=None, candidates=None):
        """Run every condition once; returns the outcome metrics per condition, with the sequence of
        behaviours each used (``behaviours``: [[name, start time s], ...]). With ``candidates``
        (n, genome length) of what is being evolved, every candidate runs on every condition and
        the list is candidate-major: index k * len(conditions) + c."""
        ev = self.ev
        n = 1
        if candidates is not None:
            n = len(candidates)
            (self.set_arbiters if self.evolving == "arbiter" else self.set_variants)(candidates)
        acc = ev.run(np.zeros((n, self.spec.genome_length)), on_step=on_step, hooks=self)
        W = n * len(self.conditions)
        hist = np.array(self.history)  # (T, W)
        out = self._outcomes(acc[:W], ev.worlds.sim.failed())
        for w, m in enumerate(out):
            seq, last = [], None
            for k, b in enumerate(hist[:, w]):
                if b != last:
                    seq.append([self.names[b], round(k * self.task.control_dt, 2)])
                    last = b
            m["behaviours"] = seq
        return out
