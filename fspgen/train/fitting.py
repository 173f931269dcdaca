"""Fitting the constants of a sampled structure by augmented random search on real rollouts.

The generator decides the *shape* of a policy (which inputs, which operators); whether that shape
walks depends on numbers it cannot sample well from three constant tokens. A linear Dim-X policy
tuned by ARS (Mania et al. 2018) walks BipedalWalker-v3, so the fitter gives every shape the same
chance: it parametrises the expressions and tunes the parameters with ARS (V1-t: antithetic
directions, the best ``top`` of them, step scaled by the reward spread) on full-length episodes
of fresh terrain seeds.

Parameters of an expression (``parametrize``):

* every decimal constant the generator put in it, starting at its sampled value;
* a gain on every input leaf, ``sK -> mul(w, sK)`` with ``w = 1`` (a sum of inputs becomes a
  linear feedback law, the shape ARS is known to solve);
* an output gain, ``e -> mul(g, e)``, ``g = 1``: the action is clipped to [-1, 1], so the gain
  sets how much of the cycle saturates.

The fitted policy is an ordinary token list with decimal constants (``instantiate``): what the
fitter scored is, token for token, what policy.json stores and every exporter prints.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ..symbolic.tokens import OPERATORS, parse_constant, parse_input

Slot = int                      # index into the parameter vector
Template = list[list[str | Slot]]
PARAM_LIMIT = 1e3               # parameters are kept in [-1e3, 1e3]: gains beyond that only saturate


def parametrize(expressions: Sequence[Sequence[str]], input_gains: bool = True,
                output_gain: bool = True) -> tuple[Template, np.ndarray]:
    """(template, initial parameters) of a list of token lists; ``instantiate(t, p0)`` is equivalent."""
    template: Template = []
    theta: list[float] = []

    def slot(value: float) -> Slot:
        theta.append(float(value))
        return len(theta) - 1

    for expr in expressions:
        out: list[str | Slot] = ["mul", slot(1.0)] if output_gain else []
        for tok in expr:
            if tok in OPERATORS:
                out.append(tok)
            elif parse_input(tok) is not None:
                out += ["mul", slot(1.0), tok] if input_gains else [tok]
            else:
                value = parse_constant(tok)
                if value is None:
                    raise ValueError(f"unknown token {tok!r}")
                out.append(slot(value))
        template.append(out)
    return template, np.array(theta)


@dataclass(frozen=True)
class Feedback:
    """Where a template's linear law sits: per expression a bias slot and one weight slot per input
    (``with_feedback``'s terms, or the whole law of the linear baseline).

    The weights are searched on *normalised* inputs (ARS V2): ``fold`` turns search parameters into
    the template's, ``w / sigma`` and ``b - sum(w mu / sigma)``, so what is scored and written is an
    ordinary expression of the raw inputs."""

    inputs: tuple[int, ...]              # input indices, in term order
    weights: tuple[tuple[int, ...], ...]  # per expression, the slot of each input's weight
    biases: tuple[int, ...]              # per expression, the slot of its bias

    def slots(self) -> np.ndarray:
        return np.array([*self.biases, *(s for w in self.weights for s in w)], dtype=int)

    def fold(self, theta: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
        out = np.array(theta, dtype=np.float64)
        idx = list(self.inputs)
        for w_slots, b in zip(self.weights, self.biases):
            w = out[list(w_slots)] / std[idx]  # sigma = inf (an input that never moved): no weight
            out[list(w_slots)] = w
            out[b] = theta[b] - float(w @ mean[idx])
        return out

    def unfold(self, numbers: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
        """The inverse of ``fold``: a law of the raw inputs as search parameters, ``w sigma`` and
        ``b + sum(w mu)``. An input that never moved (sigma = inf) gets no search weight; its raw weight times
        its constant value moves into the bias, so ``fold`` gives back the same actions on the data."""
        out = np.array(numbers, dtype=np.float64)
        idx = list(self.inputs)
        sigma = np.where(np.isfinite(std[idx]), std[idx], 0.0)
        for w_slots, b in zip(self.weights, self.biases):
            w = out[list(w_slots)]
            out[b] = numbers[b] + float(w @ mean[idx])
            out[list(w_slots)] = w * sigma
        return out

    def state(self) -> dict:
        return {"inputs": list(self.inputs), "weights": [list(w) for w in self.weights], "biases": list(self.biases)}

    @classmethod
    def from_state(cls, state: dict) -> "Feedback":
        fb = cls(tuple(int(i) for i in state["inputs"]), tuple(tuple(int(s) for s in w) for w in state["weights"]),
                 tuple(int(b) for b in state["biases"]))
        if len(fb.weights) != len(fb.biases) or any(len(w) != len(fb.inputs) for w in fb.weights):
            raise ValueError("feedback slots of different lengths")
        return fb


def with_feedback(template: Template, theta: np.ndarray,
                  inputs: Sequence[str]) -> tuple[Template, np.ndarray, Feedback]:
    """The template with ``+ b + sum_k mul(w_k, sK)`` over ``inputs`` added to each expression, all 0.

    The search often returns an open-loop gait (expressions of the clock alone): no input gain can then
    add the feedback that keeps a two-legged body upright. Starting at 0 leaves the policy as it was."""
    theta = np.asarray(theta, dtype=np.float64)
    index = tuple(parse_input(tok) for tok in inputs)
    if any(i is None for i in index):
        raise ValueError(f"not inputs: {[t for t, i in zip(inputs, index) if i is None]}")
    out: Template = []
    n = theta.size
    weights, biases = [], []
    for expr in template:
        expr = ["add", *expr, n]
        biases.append(n)
        n += 1
        slots = []
        for tok in inputs:
            expr = ["add", *expr, "mul", n, tok]
            slots.append(n)
            n += 1
        weights.append(tuple(slots))
        out.append(expr)
    return out, np.concatenate([theta, np.zeros(n - theta.size)]), Feedback(index, tuple(weights), tuple(biases))


def number_token(value: float) -> str:
    """A parameter as a decimal token: 6 significant digits, the shortest Python spelling of that."""
    return repr(float(f"{float(value):.6g}"))


def instantiate(template: Template, theta: np.ndarray) -> list[list[str]]:
    """Token lists of the template with the parameters written in."""
    return [[tok if isinstance(tok, str) else number_token(theta[tok]) for tok in expr] for expr in template]


@dataclass(frozen=True)
class ARSConfig:
    directions: int = 8      # antithetic pairs per step
    top: int = 4             # directions kept (by max of the pair's rewards)
    step_size: float = 0.05  # alpha, in units of each parameter's scale
    noise: float = 0.05      # nu, in units of each parameter's scale


class RunningMoments:
    """Mean and spread of the inputs a policy read, over every rollout so far (ARS V2's state filter).

    ARS V2 (Mania et al. 2018) explores the weights of ``W (s - mu) / sigma``: every input moves the
    action by the same amount per unit of noise, whatever its units (a hull speed of 0.3, a lidar
    range of 1, a leg angle of 1.2 rad). Inputs that never moved (spread below 1e-7) get no weight."""

    def __init__(self, n: int) -> None:
        self.count = 0.0
        self.sum = np.zeros(n)
        self.sum_sq = np.zeros(n)

    def add(self, moments: Sequence[float]) -> None:
        """Fold in a Result's ``moments`` (count, sums, sums of squares)."""
        if not moments:
            return
        n = self.sum.size
        self.count += moments[0]
        self.sum += np.asarray(moments[1:1 + n])
        self.sum_sq += np.asarray(moments[1 + n:1 + 2 * n])

    def mean_std(self) -> tuple[np.ndarray, np.ndarray]:
        """(mu, sigma); before any data (0, 1), and sigma = inf where an input never moved."""
        if self.count < 2:
            return np.zeros_like(self.sum), np.ones_like(self.sum)
        mean = self.sum / self.count
        var = np.maximum(self.sum_sq / self.count - mean ** 2, 0.0) * self.count / (self.count - 1)
        std = np.sqrt(var)
        return mean, np.where(std < 1e-7, np.inf, std)

    def state(self) -> dict:
        return {"count": self.count, "sum": self.sum.tolist(), "sum_sq": self.sum_sq.tolist()}

    @classmethod
    def from_state(cls, state: dict) -> "RunningMoments":
        m = cls(len(state["sum"]))
        m.count, m.sum, m.sum_sq = float(state["count"]), np.array(state["sum"], float), np.array(state["sum_sq"], float)
        if m.sum.shape != m.sum_sq.shape:
            raise ValueError("moments of different lengths")
        return m


Scorer = Callable[[list[list[list[str]]], int], np.ndarray]
"""(policies as token lists, step number) -> one score per policy, on that step's episodes."""


class ARSFitter:
    """ARS on one template; ``step`` takes one update, ``state`` / ``from_state`` checkpoint it (JSON-safe).

    Each parameter moves in units of its own scale, ``max(1, |p0|)``, so a constant sampled as
    5.0 and an input gain of 1 are explored in proportion.
    """

    def __init__(self, template: Template, theta0: np.ndarray, config: ARSConfig, seed: int) -> None:
        self.template = template
        self.theta = np.asarray(theta0, dtype=np.float64).copy()
        self.scale = np.maximum(1.0, np.abs(self.theta))
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.steps = 0
        self.decode: Callable[[np.ndarray], np.ndarray] | None = None
        """Search parameters -> the template's (ARS V2: the state normalisation folded in); None: the same."""

    def policy(self) -> list[list[str]]:
        return self._instantiate(self.theta)

    def numbers(self) -> np.ndarray:
        """The template's parameters of the current search point (``decode`` applied)."""
        return self.theta.copy() if self.decode is None else self.decode(self.theta)

    def _instantiate(self, theta: np.ndarray) -> list[list[str]]:
        return instantiate(self.template, theta if self.decode is None else self.decode(theta))

    def step(self, score: Scorer) -> dict:
        """One ARS update; returns the mean and best candidate score of the step."""
        c = self.config
        deltas = self.rng.standard_normal((c.directions, self.theta.size))
        cands = [self.theta + sign * c.noise * self.scale * d for d in deltas for sign in (1.0, -1.0)]
        cands = [np.clip(x, -PARAM_LIMIT, PARAM_LIMIT) for x in cands]
        rewards = np.asarray(score([self._instantiate(x) for x in cands], self.steps), dtype=np.float64)
        r_pos, r_neg = rewards[0::2], rewards[1::2]
        keep = np.argsort(-np.maximum(r_pos, r_neg), kind="stable")[: c.top]
        spread = float(np.concatenate([r_pos[keep], r_neg[keep]]).std())
        if spread > 1e-12:
            direction = ((r_pos[keep] - r_neg[keep])[:, None] * deltas[keep]).sum(0) / (c.top * spread)
            self.theta = np.clip(self.theta + c.step_size * self.scale * direction, -PARAM_LIMIT, PARAM_LIMIT)
        self.steps += 1
        return {"mean": float(rewards.mean()), "best": float(rewards.max())}

    # -- checkpoint -------------------------------------------------------------------------------
    def state(self) -> dict:
        return {"template": self.template, "theta": self.theta.tolist(), "scale": self.scale.tolist(),
                "config": asdict(self.config), "rng": self.rng.bit_generator.state, "steps": self.steps}

    @classmethod
    def from_state(cls, state: dict) -> "ARSFitter":
        fitter = cls(state["template"], np.array(state["theta"]), ARSConfig(**state["config"]), 0)
        fitter.scale = np.array(state["scale"])
        fitter.rng.bit_generator.state = state["rng"]
        fitter.steps = int(state["steps"])
        return fitter


Actions = Callable[[list[list[str]]], np.ndarray]
"""Token lists of a policy -> its finished (clipped) actions on a fixed set of observation rows."""


def action_effects(fitter: ARSFitter, actions: Actions, slots: Sequence[int]) -> np.ndarray:
    """How far one unit of the fitter's noise on each of ``slots`` moves the action: the RMS change of the
    clipped actions over the rows, per unit of noise, by a forward difference at the current point."""
    nu = fitter.config.noise
    base = actions(fitter._instantiate(fitter.theta))
    out = np.zeros(len(slots))
    for k, i in enumerate(slots):
        theta = fitter.theta.copy()
        theta[i] += nu * fitter.scale[i]
        out[k] = float(np.sqrt(np.mean((actions(fitter._instantiate(theta)) - base) ** 2))) / nu
    return out


def cap_effects(fitter: ARSFitter, actions: Actions, slots: Sequence[int], cap: float) -> np.ndarray:
    """Shrink the scale of every slot whose unit of noise moves the action by more than ``cap`` RMS, to
    ``cap`` (``--fit-scale effect``); returns the effects measured before.

    ARS perturbs every number at once, and a number's scale is ``max(1, |value|)``: a constant inside a
    sine or a divisor, or the large bias of a law folded from normalised inputs, can then move the action
    several times more per unit of noise than a feedback weight does, and its noise drowns the reward
    differences the feedback law is learned from. No scale is raised: a number that barely moves the
    action where the policy walks is left as it is."""
    slots = np.asarray(slots, dtype=int)
    effects = action_effects(fitter, actions, slots)
    fitter.scale[slots] *= np.minimum(1.0, cap / np.maximum(effects, 1e-12))
    return effects
