"""fspgen: symbolic locomotion policies (FSP + Dim-X) and their embedded exports."""

import gymnasium as _gym

from .envs import ENV_ID, MAX_EPISODE_STEPS, MultiLegWalker
from .errors import FspgenError

__version__ = "0.1.0"

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="fspgen.envs:MultiLegWalker", max_episode_steps=MAX_EPISODE_STEPS)

__all__ = ["ENV_ID", "FspgenError", "MultiLegWalker", "__version__"]
