"""Environments: the N-legged Box2D walker family."""

from .multileg_walker import DEFAULT_PERIOD, MultiLegWalker, check_legs, period_from_omega

ENV_ID = "fspgen/MultiLegWalker-v0"
MAX_EPISODE_STEPS = 1000

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "DEFAULT_PERIOD", "MultiLegWalker", "check_legs", "period_from_omega"]
