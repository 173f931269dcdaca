"""Environments: the N-legged Box2D walker family."""

from ..spec import DEFAULT_PERIOD, ENV_ID, MAX_EPISODE_STEPS, check_legs, period_from_omega
from .multileg_walker import MultiLegWalker

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "DEFAULT_PERIOD", "MultiLegWalker", "check_legs", "period_from_omega"]
