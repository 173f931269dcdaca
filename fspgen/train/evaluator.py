"""The joint policy evaluator (paper §III-B): R(π) for a whole batch of sampled policies.

It is the hot loop of training, so:

* worker processes keep their environments alive between iterations (a
  ``Backend`` maps tasks to results; ``ProcessBackend`` is the local pool, and a
  cluster backend only needs the same ``map``);
* episodes end on a fall, and, in training, when the walker has stalled
  (``stall_steps`` steps without ``stall_distance`` of progress);
* a policy sampled again is not simulated again: results are cached by the
  canonical tokens, the phases and the evaluation seeds;
* episode seeds are fixed per run, so returns compare across iterations.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import signal
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..dimx import DimX
from ..envs import MultiLegWalker
from ..spec import DEFAULT_PERIOD, FILE_TORQUE_COST, LEG_INPUT_DIM, LEG_OBS_DIM, MAX_EPISODE_STEPS
from ..symbolic import Program, compile_program
from ..symbolic.program import canonical_tokens


@dataclass(frozen=True)
class EnvSpec:
    """The walker a run simulates and what its Dim-X rows carry (``side``: the 21st input, ``spec.SIDE``)."""

    legs: int
    period: int = DEFAULT_PERIOD
    torque_cost: str = FILE_TORQUE_COST
    side: bool = False

    @property
    def leg_inputs(self) -> int:
        """The width of the run's Dim-X rows: the expressions it evaluates read s0 … s(leg_inputs - 1)."""
        return LEG_INPUT_DIM if self.side else LEG_OBS_DIM


@dataclass(frozen=True)
class Task:
    expressions: tuple[tuple[str, ...], ...]
    phases: tuple[float, ...] | None     # None: global policy (no Dim-X)
    env: EnvSpec
    seeds: tuple[int, ...]
    max_steps: int
    stall_steps: int
    stall_distance: float
    anchor: str | None = None            # ANCHORS key: a network drives the actions the expressions do not
    slots: tuple[int, ...] = ()          # with an anchor: the (leg-level) action each expression sets
    moments: bool = False                # also return the moments of the rows the policy read (ARS V2)


@dataclass
class Result:
    ret: float
    distance: float
    steps: int
    falls: float = 0.0  # fraction of the episodes that ended in a fall
    moments: tuple[float, ...] = ()  # with Task.moments: (count, sum of each input, sum of its square)
    episodes: int = 1  # how many episodes the means are over (``steps`` is their total)


_ENVS: dict[tuple[int, int, str], MultiLegWalker] = {}
ANCHORS: dict[str, object] = {}
"""DSP's anchor networks (NNPolicy) by key, in every worker: ``Backend.share`` puts them there (a pool's
workers inherit them at fork, a Ray actor reads them from the object store); a task names its anchor by key."""


def share_anchor(key: str, text: str) -> None:
    """Register the network in ``text`` (an NN policy file's JSON) as anchor ``key`` in this process."""
    from ..nn_policy import NNPolicy
    from ..reading import parse_json

    ANCHORS[key] = NNPolicy.from_dict(parse_json(text, key))
MATH_ROWS = 16


def _env(spec: EnvSpec) -> MultiLegWalker:
    key = (spec.legs, spec.period, spec.torque_cost)  # the side is the rows', not the walker's
    env = _ENVS.get(key)
    if env is None:
        env = _ENVS[key] = MultiLegWalker(legs=spec.legs, period=spec.period, torque_cost=spec.torque_cost,
                                          fresh_world=True)
    return env


def run_task(task: Task) -> Result:
    """Simulate one policy for its episodes (runs inside a worker)."""
    env = _env(task.env)
    n_in = task.env.leg_inputs if task.phases is not None else env.obs_dim
    program = Program(task.expressions, n_in)
    dimx = DimX(env.legs, env.period, np.array(task.phases), task.env.side) if task.phases is not None else None
    if dimx is None or env.legs <= MATH_ROWS:
        # few rows (a global policy has one): scalar Python per row beats numpy's per-call overhead
        # (bench/expr_speed.py; a 2-leg global linear law: 149 us a step in numpy, a few in math)
        row_fn = compile_program(program, "math")

        def fn(rows: np.ndarray) -> np.ndarray:
            return np.array([row_fn(r) for r in rows.tolist()])
    else:
        fn = compile_program(program, "numpy")
    if task.anchor is not None:
        fn = _anchored(fn, ANCHORS[task.anchor], list(task.slots), dimx)
    total_ret = total_dist = 0.0
    steps = falls = 0
    sums = np.zeros((2, n_in)) if task.moments else None
    rows_read = 0
    for seed in task.seeds:
        obs, _ = env.reset(seed=seed)
        best_x, best_at, ret = 0.0, 0, 0.0
        for t in range(task.max_steps):
            if task.anchor is not None:
                act = fn(obs, t)
            else:
                rows = dimx.leg_obs(obs, t) if dimx else obs[None, :]
                if sums is not None:
                    sums[0] += rows.sum(0)
                    sums[1] += np.square(rows).sum(0)
                    rows_read += len(rows)
                act = DimX.global_action(fn(rows)) if dimx else fn(rows)[0]
            obs, r, terminated, _, info = env.step(act)
            ret += r
            steps += 1
            d = info["distance"]
            if d > best_x + task.stall_distance:
                best_x, best_at = d, t
            if terminated or (task.stall_steps and t - best_at >= task.stall_steps):
                break
        total_ret += ret
        total_dist += info["distance"]
        falls += env.fell
    k = len(task.seeds)
    moments = () if sums is None else (float(rows_read), *sums.ravel().tolist())
    return Result(total_ret / k, total_dist / k, steps, falls / k, moments, k)


def _anchored(fn, anchor, slots: list[int], dimx: DimX | None):
    """(obs, t) -> action: the anchor network's action with the expressions' dimensions replaced."""
    def act(obs: np.ndarray, t: int) -> np.ndarray:
        base = anchor.act(obs, t)
        if dimx is None:
            base[slots] = fn(obs[None, :])[0]
            return base
        legs = base.reshape(dimx.legs, -1)
        legs[:, slots] = fn(dimx.leg_obs(obs, t))
        return legs.reshape(-1)

    return act


class Backend(Protocol):
    def map(self, tasks: Sequence[Task]) -> list[Result]: ...
    def share(self, key: str, text: str) -> None: ...  # an anchor network every worker's tasks may name
    def close(self) -> None: ...


class InlineBackend:
    """Evaluate in this process (tests, one core)."""

    def map(self, tasks: Sequence[Task]) -> list[Result]:
        return [run_task(t) for t in tasks]

    def share(self, key: str, text: str) -> None:
        share_anchor(key, text)

    def close(self) -> None:
        pass


def _worker_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the trainer's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a worker forked from a running trainer just ends


class ProcessBackend:
    """A pool of worker processes that keep their environments between iterations."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool = None  # forked at the first map, so that the workers inherit every shared anchor

    def map(self, tasks: Sequence[Task]) -> list[Result]:
        if self._pool is None:
            self._pool = mp.get_context("fork").Pool(self.workers, initializer=_worker_signals)
        chunk = max(1, len(tasks) // (self.workers * 8))
        return self._pool.map(run_task, tasks, chunksize=chunk)

    def share(self, key: str, text: str) -> None:
        share_anchor(key, text)
        self.close()  # workers forked before it lack it; the next map forks new ones

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


BACKENDS = ("pool", "ray")


@dataclass
class JointEvaluator:
    """Batch evaluation with a result cache; counts steps and cache hits for metrics."""

    env: EnvSpec
    seeds: tuple[int, ...]
    max_steps: int = MAX_EPISODE_STEPS
    stall_steps: int = 0
    stall_distance: float = 0.1
    backend: Backend = field(default_factory=InlineBackend)
    cache: dict = field(default_factory=dict)
    env_steps: int = 0
    cache_hits: int = 0
    anchor: str | None = None                # DSP: a registered network drives the other dimensions
    prefix: tuple[tuple[str, ...], ...] = ()  # DSP: expressions already fixed, before each evaluated one
    moments: bool = False                     # ARS V2: results carry the moments of the inputs read

    def results(self, policies: Sequence[Sequence[Sequence[str]]],
                phases: Sequence[Sequence[float] | None]) -> list[Result]:
        """The Result of every policy, in order.

        Policies are simulated in their canonical spelling (``canonical_tokens``), which gives the
        same actions bit for bit, so a reordered duplicate is a cache hit and never a different result.
        """
        slots = tuple(range(len(self.prefix) + 1)) if self.anchor else ()
        tasks = [Task(self.prefix + tuple(canonical_tokens(e) for e in p),
                      None if ph is None else tuple(float(x) for x in ph),
                      self.env, self.seeds, self.max_steps, self.stall_steps, self.stall_distance,
                      self.anchor, slots[: len(self.prefix) + len(p)], self.moments)
                 for p, ph in zip(policies, phases)]
        todo = list(dict.fromkeys(t for t in tasks if t not in self.cache))
        self.cache_hits += len(tasks) - len(todo)
        for task, res in zip(todo, self.backend.map(todo)):
            self.cache[task] = res
            self.env_steps += res.steps
        return [self.cache[t] for t in tasks]

    def evaluate(self, policies: Sequence[Sequence[Sequence[str]]],
                 phases: Sequence[Sequence[float] | None]) -> tuple[np.ndarray, np.ndarray]:
        """Mean return and mean distance of every policy, in order."""
        results = self.results(policies, phases)
        return np.array([r.ret for r in results]), np.array([r.distance for r in results])


def measure_moments(spec: EnvSpec, seeds: tuple[int, ...], expressions: Sequence[Sequence[str]],
                    phases: Sequence[float] | None, moments, backend: Backend, stall_steps: int = 0) -> int:
    """Drive one policy for full episodes on ``seeds`` and add the moments of the inputs it read to ``moments``
    (a ``fitting.RunningMoments``): how ARS V2 learns the units of a law it did not start at zero. Returns the
    environment steps spent."""
    ev = JointEvaluator(spec, seeds, max_steps=MAX_EPISODE_STEPS, stall_steps=stall_steps, backend=backend,
                        moments=True)
    for r in ev.results([expressions], [phases]):
        moments.add(r.moments)
    return ev.env_steps


def cache_to_json(cache: dict[Task, Result]) -> str:
    """The evaluation cache as JSON text (checkpoints hold no pickles: they are read back on --resume)."""
    return json.dumps([[[list(e) for e in t.expressions], None if t.phases is None else list(t.phases),
                        [t.env.legs, t.env.period, t.env.torque_cost, t.env.side], list(t.seeds), t.max_steps,
                        t.stall_steps,
                        t.stall_distance, [r.ret, r.distance, r.steps, r.falls, *r.moments], t.anchor, list(t.slots),
                        t.moments]
                       for t, r in cache.items()])


def cache_from_json(text: str) -> dict[Task, Result]:
    """Inverse of ``cache_to_json``; raises ValueError/TypeError on anything else."""
    out: dict[Task, Result] = {}
    for exprs, phases, env, seeds, max_steps, stall_steps, stall_distance, res, anchor, slots, *rest in json.loads(text):
        task = Task(tuple(tuple(str(tok) for tok in e) for e in exprs),
                    None if phases is None else tuple(float(p) for p in phases),
                    EnvSpec(int(env[0]), int(env[1]), str(env[2]), bool(env[3]) if len(env) > 3 else False),  # older: no side
                    tuple(int(x) for x in seeds), int(max_steps),
                    int(stall_steps), float(stall_distance), None if anchor is None else str(anchor),
                    tuple(int(x) for x in slots), bool(rest[0]) if rest else False)  # older checkpoints: no moments
        out[task] = Result(float(res[0]), float(res[1]), int(res[2]), float(res[3]), tuple(float(x) for x in res[4:]),
                           max(1, len(task.seeds)))
    return out
