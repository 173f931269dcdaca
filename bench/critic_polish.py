"""Critic-guided polish: TD3 with a symbolic Dim-X actor, the critic warm-started from a trained TD3 run.

ARS polishes an expression's numbers by perturbing them and walking; at 2 legs it stops at a full-torque gait
(the zoo: 49 m, stock return 193). TD3 finds a light fast gait in a few hundred thousand steps, by following its
critic's gradient. This measures whether the same gradient, applied to the *numbers of a symbolic structure*
(every constant, input gain and output gain of ``fitting.parametrize``), moves a symbolic policy toward the
return of 300: the actor is ``symbolic.differentiable.TorchProgram`` on every leg's 20-value row, the critic and
its optimiser (and, without ``--fresh-buffer``, the replay buffer) come from an ``nn-dimx`` checkpoint (same
observation: the global one with the cos channel), and SB3's TD3 runs on with the symbolic actor collecting.

Each number moves in units of its effect (``theta = theta0 + scale * u``, Adam on ``u`` at TD3's learning rate):
``scale_i`` is the change of number i that moves the clipped actions by ``--step`` on average over one rollout of
the start policy, so that a clock's frequency (whose 5 % changes the phase by 1.5 rad) and a small gain move the
gait alike. For ``--warmup`` steps the actor is frozen (scale 0) while the critic learns the symbolic actor's
own value. Every ``--validate-every`` steps the actor is written as a policy.json and walked on
``--validate-episodes`` held-out seeds; the best by held-out return with falls costing ``--fall-cost`` is kept.

Usage:
    python bench/critic_polish.py --critic RUN_DIR --start POLICY.json -o OUT [--steps 100000] [--step 0.01]
        [--warmup 30000] [--fresh-buffer] [--probe 0.3,1,3,10]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np
import torch

from fspgen import spec
from fspgen.errors import FspgenError
from fspgen.policy import Policy
from fspgen.rollout import rollout
from fspgen.symbolic.differentiable import TorchProgram
from fspgen.reading import read_torch_checkpoint
from fspgen.train.fitting import instantiate, parametrize
from fspgen.train.nn.engine_sb3 import leg_rows, register_leg_rows
from fspgen.train.selection import SCREEN_STREAM, held_out_seeds


CAP = 0.05


def effect_scales(program: TorchProgram, theta0: np.ndarray, rows: np.ndarray, step: float) -> np.ndarray:
    """Per number, the change that moves the clipped actions on ``rows`` by ``step`` on average (finite
    differences of 1 % of the number's size), at most ``CAP`` of the number's size (a number with little effect
    here, inside a saturated action, would otherwise get a scale that throws it far out on the first steps)."""
    X = torch.tensor(rows, dtype=torch.float64)
    theta = torch.tensor(theta0, dtype=torch.float64)
    effect = np.zeros(len(theta0))
    with torch.no_grad():
        base = program(X, theta)
        for i in range(len(theta0)):
            h = 0.01 * max(abs(theta0[i]), 0.1)
            t = theta.clone()
            t[i] += h
            effect[i] = float((program(X, t) - base).abs().mean()) / h
    cap = CAP * np.maximum(np.abs(theta0), 0.1)
    return np.minimum(np.where(effect > 1e-9, step / np.maximum(effect, 1e-9), cap), cap)


def symbolic_policy_class(program: TorchProgram, theta0: np.ndarray, scale: np.ndarray, legs: int,
                          phases: list[float]):
    from stable_baselines3.td3.policies import Actor, TD3Policy

    class SymbolicActor(Actor):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            self.mu = None
            self.program = program
            self.u = torch.nn.Parameter(torch.zeros(len(theta0), dtype=torch.float64))
            self.register_buffer("theta0", torch.tensor(theta0, dtype=torch.float64))
            self.register_buffer("scale", torch.tensor(scale, dtype=torch.float64))
            self.register_buffer("gate", torch.ones((), dtype=torch.float64))
            register_leg_rows(self, legs, phases, torch.float64)

        def theta(self) -> torch.Tensor:
            return self.theta0 + self.gate * self.scale * self.u

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            flat = leg_rows(self, obs.double()).reshape(-1, spec.LEG_OBS_DIM)
            return self.program(flat, self.theta()).reshape(obs.shape[0], -1).float()

    class SymbolicTD3Policy(TD3Policy):
        def make_actor(self, features_extractor=None):
            kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
            return SymbolicActor(**kwargs).to(self.device)

    return SymbolicTD3Policy


def probe(model, a, amounts: list[float], validate) -> None:
    """The critic's gradient at the states the symbolic actor visited in the warmup (the newest transitions),
    as a direction of unit mean effect per number, then the held-out walk at each amount along it."""
    rb = model.replay_buffer
    end = rb.pos
    obs = torch.tensor(rb.observations[max(0, end - a.warmup):end, 0], dtype=torch.float32)
    actor = model.actor
    actor.gate.fill_(1.0)
    actor.u.grad = None
    q = model.critic.q1_forward(obs, actor(obs)).mean()
    (-q).backward()   # a loss, as TD3's actor step descends it (the clip's gradient depends on the sign)
    q = q.detach()
    g = -actor.u.grad.detach().clone()
    direction = g / g.abs().max()
    print(f"critic Q at the start {float(q):.2f}; gradient |g| max {float(g.abs().max()):.3g}, "
          f"{int((g.abs() > 0.1 * g.abs().max()).sum())} numbers above a tenth of it", flush=True)
    with torch.no_grad():
        for amount in amounts:
            actor.u.copy_(amount * direction)
            qa = float(model.critic.q1_forward(obs, actor(obs)).mean())
            print(f"amount {amount}: critic Q {qa:.2f}", flush=True)
            validate(int(amount * 1000), 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--critic", type=Path, required=True, help="an nn-dimx run folder (its checkpoint.pt)")
    ap.add_argument("--start", type=Path, required=True, help="the Dim-X symbolic policy.json to polish")
    ap.add_argument("-o", "--output", type=Path, required=True)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--step", type=float, default=0.1, help="u's unit: its mean effect on the clipped actions")
    ap.add_argument("--warmup", type=int, default=5000, help="steps with the actor frozen, the critic learning")
    ap.add_argument("--noise", type=float, default=0.1, help="exploration noise (TD3's: 0.1)")
    ap.add_argument("--validate-every", type=int, default=5000)
    ap.add_argument("--fall-cost", type=float, default=100.0, help="return a held-out fall costs in selection")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fresh-buffer", action="store_true", help="start with an empty replay buffer (the critic "
                    "learns from the symbolic actor's transitions only)")
    ap.add_argument("--validate-episodes", type=int, default=8)
    ap.add_argument("--probe", default="", help="after the warmup, instead of training: walk the start moved "
                    "along the critic's gradient by each of these comma-separated amounts (in effect units)")
    a = ap.parse_args()
    torch.set_num_threads(1)

    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    from fspgen.envs import MultiLegWalker
    from fspgen.train.nn.trainer import TD3Walker

    state = read_torch_checkpoint(a.critic / "checkpoint.pt", "NN")
    c = state["config"]
    start = Policy.load(a.start)
    if not start.dimx or start.legs != c["legs"] or not c["dimx"]:
        raise FspgenError("--start must be a Dim-X policy and --critic an nn-dimx run, same legs")
    phases = list(start.phases)
    template, theta0 = parametrize(start.expressions)
    walker = TD3Walker(MultiLegWalker(legs=c["legs"], period=c["period"], torque_cost=c["torque_cost"]),
                       c["period"], with_cos=True)
    n_act = walker.action_space.shape[0]
    program = TorchProgram(template)
    first = rollout(start.make_env(), start.act, seed=a.seed, record=True).observations
    rows = np.concatenate([start.program_rows(o, t) for t, o in enumerate(first)])
    scale = effect_scales(program, theta0, rows, a.step)
    print(f"{len(theta0)} numbers; effect scales {scale.min():.3g} .. {scale.max():.3g}", flush=True)
    model = TD3(symbolic_policy_class(program, theta0, scale, c["legs"], phases), walker,
                policy_kwargs={"net_arch": [int(w) for w in c["net"].split(",")]}, learning_rate=c["learning_rate"],
                buffer_size=c["buffer_size"], learning_starts=0, batch_size=c["nn_batch_size"], gamma=c["gamma"],
                train_freq=1, gradient_steps=1, action_noise=NormalActionNoise(np.zeros(n_act), a.noise * np.ones(n_act)),
                seed=a.seed, device="cpu", verbose=0)
    critic = {k: v for k, v in state["policy"].items() if k.startswith("critic")}
    try:
        model.policy.load_state_dict(critic, strict=False)
    except RuntimeError:
        raise FspgenError(f"{a.critic}: its critic does not fit a {c['legs']}-leg nn-dimx model")
    model.critic.optimizer.load_state_dict(state["critic_optim"])
    rb = model.replay_buffer
    if not a.fresh_buffer:
        for key, value in state["buffer"].items():
            getattr(rb, key)[: len(value)] = value.numpy()
        rb.pos, rb.full = state["buffer_pos"], state["buffer_full"]

    held_out = held_out_seeds(a.seed, SCREEN_STREAM, a.validate_episodes)  # the nn trainer's validation seeds
    a.output.mkdir(parents=True, exist_ok=True)
    log = open(a.output / "metrics.csv", "w", newline="")
    out = csv.writer(log)
    out.writerow(["timesteps", "return", "distance", "falls", "score", "best_score", "seconds"])
    best = -math.inf

    def validate(steps: int, t0: float) -> None:
        nonlocal best
        theta = model.actor.theta().detach().numpy()
        pol = Policy(legs=start.legs, expressions=instantiate(template, theta), dimx=True, phases=phases,
                     period=start.period, torque_cost=start.torque_cost)
        env = pol.make_env(fresh_world=True)
        eps = [rollout(env, pol.act, seed=s) for s in held_out]
        ret, dist = float(np.mean([e.ret for e in eps])), float(np.mean([e.distance for e in eps]))
        falls = float(np.mean([e.fell for e in eps]))
        score = ret - a.fall_cost * falls
        if score > best:
            best = score
            pol.meta = {"method": "fsp-dimx", "polish": "critic", "timesteps": steps, "validation_return": ret,
                        "validation_distance": dist, "validation_falls": falls, "start": str(a.start)}
            pol.save(a.output / "policy.json")
        out.writerow([steps, f"{ret:.2f}", f"{dist:.2f}", f"{falls:.3f}", f"{score:.2f}", f"{best:.2f}",
                      f"{time.perf_counter() - t0:.0f}"])
        log.flush()
        print(f"{steps:>7} steps: held-out return {ret:7.2f}, {dist:6.2f} m, falls {falls:.2f}; best {best:.2f}",
              flush=True)

    t0 = time.perf_counter()
    validate(0, t0)
    steps = 0
    for actor in (model.actor, model.actor_target):
        actor.gate.fill_(0.0 if a.warmup else 1.0)
    warm = a.output / "warm.pt"  # the probe's warmed critic and the states it judges at (only those)
    if a.probe and warm.exists():
        w = torch.load(warm, weights_only=True)
        model.policy.load_state_dict(w["critic"], strict=False)
        rb.observations[: len(w["obs"])] = w["obs"].numpy()
        rb.pos = len(w["obs"])
    elif a.probe:
        model.learn(total_timesteps=a.warmup, reset_num_timesteps=False, progress_bar=False)
        torch.save({"critic": {k: v for k, v in model.policy.state_dict().items() if k.startswith("critic")},
                    "obs": torch.from_numpy(rb.observations[: rb.pos].copy())}, warm)
    if a.probe:
        probe(model, a, [float(v) for v in a.probe.split(",")], validate)
        return
    try:
        while steps < a.steps:
            if a.warmup and steps >= a.warmup:
                for actor in (model.actor, model.actor_target):
                    actor.gate.fill_(1.0)
            model.learn(total_timesteps=a.validate_every, reset_num_timesteps=False, progress_bar=False)
            steps = int(model.num_timesteps)
            validate(steps, t0)
    except KeyboardInterrupt:
        print("stopped", flush=True)
    np.save(a.output / "theta.npy", model.actor.theta().detach().numpy())
    (a.output / "template.json").write_text(json.dumps(template))


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("critic_polish.py", main))
