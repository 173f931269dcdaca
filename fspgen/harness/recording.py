"""What verify, bench and mcu share: reference recordings, export loading, tolerances, the machine.

Kept apart so that the three harness commands depend on this module and never on each other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import export as exporter
from ..export import targets
from ..export.lowering import Lowered
from ..export.target import Controller
from ..policy import Policy
from ..rollout import rollout
from ..spec import MAX_EPISODE_STEPS

PREFIX = "fsp_policy"
"""The prefix the harness exports with (any valid one would do; the files are its own)."""
T_MAX = 2 ** 32 - 1
"""The largest step counter of the C API: checks replay observations near it."""
OPEN_LOOP_TOLERANCE = 1e-4
"""Max |action difference| export vs reference: float32 rounding is ~1e-6, more means a formula differs."""


def record(policy: Policy, seeds: int, steps: int = MAX_EPISODE_STEPS) -> tuple[np.ndarray, np.ndarray]:
    """Observations and step counters from reference rollouts on seeds 0…seeds-1 (falls included)."""
    env = policy.make_env()
    obs, ts = [], []
    for seed in range(seeds):
        ep = rollout(env, policy.act, seed=seed, steps=steps, record=True)
        obs.extend(ep.observations)
        ts.extend(range(len(ep.observations)))
    return np.array(obs), np.array(ts, dtype=np.int64)


def build_controller(policy: Policy, lang: str, workdir: Path, lowered: Lowered | None = None,
                     math: str = "libm") -> Controller:
    """Export ``policy`` in ``lang`` into ``workdir`` and load it as a callable (obs, t) -> action."""
    paths = exporter.export(policy, lang, workdir, PREFIX, lowered=lowered, math=math)
    return targets.get(lang).load(policy, paths, workdir, PREFIX)


