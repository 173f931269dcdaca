"""fspgen: symbolic locomotion policies (FSP + Dim-X) and their embedded exports.

Public API (imported lazily, so ``import fspgen`` stays light)::

    from fspgen import Policy, MultiLegWalker, export_policy, evaluate_policy, hand_gait
    policy = Policy.load("policy.json")
    policy.act(obs, t)                               # global action for a raw observation
    export_policy(policy, "c", Path("out"))          # or "python"; returns the written paths

(``export_policy`` is ``fspgen.export.export``; the short name belongs to the subpackage.)
    evaluate_policy(policy, episodes=100)            # the paper's distance measure

``import fspgen`` registers ``fspgen/MultiLegWalker-v0`` with gymnasium.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as _gym

from .errors import FspgenError
from .spec import ENV_ID, MAX_EPISODE_STEPS

__version__ = "0.1.0"

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="fspgen.envs:MultiLegWalker", max_episode_steps=MAX_EPISODE_STEPS)

if TYPE_CHECKING:
    from .envs import MultiLegWalker
    from .evaluation import evaluate_policy
    from .export import export as export_policy
    from .gaits import hand_gait
    from .policy import Policy

_LAZY = {"Policy": ("policy", "Policy"), "MultiLegWalker": ("envs", "MultiLegWalker"),
         "export_policy": ("export", "export"), "evaluate_policy": ("evaluation", "evaluate_policy"),
         "hand_gait": ("gaits", "hand_gait")}
__all__ = ["ENV_ID", "FspgenError", "MultiLegWalker", "Policy", "__version__", "evaluate_policy", "export_policy",
           "hand_gait"]


def __getattr__(name: str) -> Any:
    """The public names, imported on first use (Box2D, sympy and jinja2 only when needed)."""
    if name not in _LAZY:
        raise AttributeError(f"module 'fspgen' has no attribute {name!r}")
    import importlib

    module, attr = _LAZY[name]
    value = getattr(importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value
    return value
