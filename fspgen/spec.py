"""The walker's interface in numbers: one definition that every part derives from.

What a controller reads and writes is fixed by DESIGN.md (contracts 1-3); this module is the
only place that spells it out. The environment fills observations with these offsets, Dim-X
gathers leg-centric rows with them, a Policy sizes itself from them, the exporters print
them into the generated code's context, and the harness sizes buffers and test vectors
with them. Nothing here imports more than the standard library and numpy, so every
command can use it without paying for Box2D, sympy or torch.

Observation (global, ``obs_dim(N) = 15 + 5N`` values)
-----------------------------------------------------
``[CLOCK]``                          sin(omega * (t mod P)), the gait clock
``[HULL_START : HULL_START + 4]``    hull angle, angular velocity, vx, vy
``[leg_start(i) : leg_start(i) + 5]`` leg i: hip angle, hip speed, knee angle, knee speed, contact
``[lidar_start(N) : obs_dim(N)]``    10 lidar fractions

Action (``act_dim(N) = 2N`` values): ``[hip_0, knee_0, hip_1, knee_1, ...]`` in [-1, 1].

Leg-centric observation (Dim-X, ``LEG_OBS_DIM = 20`` values, and the side: ``LEG_INPUT_DIM = 21``)
--------------------------------------------------------------------------------------------------
``[clock with the leg's phase, hull(4), leg_i(5), lidar(10)]``, then ``[SIDE]`` = cos(phi_i), the leg's
side (+1 / -1 for the alternating gait's legs 0 / 1): a constant per leg that lets one shared law hold
the legs of a pair differently (docs/leg-identity-2026-12-18.md). Appended, so a policy written before it
reads the same 20 values; a symbolic Dim-X policy may read ``s20``, a TD3 actor reads the first 20. Inputs
``LEG_LOCAL_INPUTS`` differ between legs, the others are the same for every leg of a step.

Clock
-----
``omega = 2*pi/P`` for a whole period of P steps; the angle is ``omega * (t mod P)``, so it is
exact for every t (a float counter would lose the phase after a few hours of walking).

Finish rule
-----------
Every backend ends an action the same way: NaN becomes 0, then the value is clipped to
``[ACTION_LOW, ACTION_HIGH]`` (so +inf is full torque forward, -inf full torque back). An infinity is an
action that overflowed in one direction: float32 overflows where float64 does not (a product of five
``exp``: 2.7e43), and the clip makes both forms give the same saturated action; mapping it to 0 made the
C and the float64 reference differ by the whole range.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import FspgenError, shown

ENV_ID = "fspgen/MultiLegWalker-v0"

# -- sizes -------------------------------------------------------------------------------------------
MAX_LEGS = 128
MAX_EPISODE_STEPS = 1000
"""Length of an evaluation episode (the paper's "distance traversed in 1000 steps")."""
DEFAULT_PERIOD = 60
"""Gait clock period in steps (omega = 2*pi/60)."""
MAX_PERIOD = 1_000_000
"""The slowest clock a policy may name: a thousand evaluation episodes per cycle. Beyond it the clock is a
constant, and the C's ``t % P`` and ``omega`` would lose the period in float32 and int32."""

FALL_REWARD = -100.0
"""BipedalWalker-v3's reward for the step that falls (it replaces that step's reward)."""
PROGRESS_REWARD = 130
"""BipedalWalker-v3's shaping for progress: ``PROGRESS_REWARD * x / SCALE`` for the hull at x (an int, so the
walker's reward is the stock env's to the bit)."""
TORQUE_COSTS = ("sum", "per_pair")
"""How the torque cost is charged: "sum" over every joint (paper eq. 17), "per_pair" divided by N/2."""
FILE_TORQUE_COST = "sum"
"""The env's torque cost, and a policy file's where it names none: the paper's reward (at 2 legs, exactly
BipedalWalker-v3's)."""
TRAINING_TORQUE_COST = "per_pair"
"""What every trainer charges by default: with the summed cost a 128-leg walker pays ~64× more for moving
than it earns for progress and learns to stand still (``--torque-cost sum`` for the paper's)."""
TORQUE_COST_HELP = "torque cost: sum over joints (paper eq. 17) or per leg pair"
EVAL_SEED = 1000
"""The first seed of ``fspgen eval``'s episodes (1000, 1001, …): disjoint from every training stream's
draws in practice, and the same everywhere a distance is reported."""

HULL_DIM = 4
LEG_DIM = 5
LIDAR_DIM = 10
JOINTS_PER_LEG = 2

# -- global observation ------------------------------------------------------------------------------
CLOCK = 0
HULL_START = 1
LEGS_START = HULL_START + HULL_DIM


def leg_start(leg: Any) -> Any:
    """Index of leg ``leg``'s first value in the global observation (works on numpy arrays)."""
    return LEGS_START + LEG_DIM * leg


def lidar_start(legs: int) -> int:
    return LEGS_START + LEG_DIM * legs


def obs_dim(legs: int) -> int:
    return lidar_start(legs) + LIDAR_DIM


def act_dim(legs: int) -> int:
    return JOINTS_PER_LEG * legs


# -- leg-centric observation (Dim-X) -----------------------------------------------------------------
LEG_OBS_HULL = 1
LEG_OBS_LEG = LEG_OBS_HULL + HULL_DIM
LEG_OBS_LIDAR = LEG_OBS_LEG + LEG_DIM
LEG_OBS_DIM = LEG_OBS_LIDAR + LIDAR_DIM
"""The leg row gathered from the observation (and the phased clock): what a TD3 actor reads."""
SIDE = LEG_OBS_DIM
"""The side input ``s20 = cos(phi_i)``: a constant per leg, from its phase alone."""
LEG_INPUT_DIM = SIDE + 1
"""What a symbolic Dim-X expression may read: the leg row and the side."""
LEG_ACT_DIM = JOINTS_PER_LEG
LEG_LOCAL_INPUTS = frozenset({CLOCK, *range(LEG_OBS_LEG, LEG_OBS_LIDAR), SIDE})
"""Leg-centric inputs that differ between legs: the phased clock, the leg's joint state and its side."""
PHASE_INPUTS = frozenset({CLOCK, SIDE})
"""The leg-centric inputs that depend on the leg through its phase alone (the same for legs that share one)."""


def leg_side(phase: float) -> float:
    """The side input of a leg with phase ``phase``: cos(phi), one definition for every evaluator and exporter."""
    return math.cos(phase)


def leg_input_source(k: int, legs: int) -> tuple[str, int]:
    """Where leg-centric input ``k`` comes from: ("clock", 0), ("side", 0), ("shared", global index) or
    ("leg", offset within the leg's block)."""
    if k == CLOCK:
        return "clock", 0
    if k == SIDE:
        return "side", 0
    if k < LEG_OBS_LEG:
        return "shared", HULL_START + (k - LEG_OBS_HULL)
    if k < LEG_OBS_LIDAR:
        return "leg", k - LEG_OBS_LEG
    return "shared", lidar_start(legs) + (k - LEG_OBS_LIDAR)


def leg_gather_index(legs: int) -> np.ndarray:
    """(legs, 20) index that gathers every leg-centric row from a global observation.

    Column 0 (the clock) is a placeholder: the phased clock is computed, not gathered (and so is the side,
    which is no observation at all and has no column here).
    """
    idx = np.empty((legs, LEG_OBS_DIM), dtype=np.intp)
    idx[:, CLOCK] = CLOCK
    idx[:, LEG_OBS_HULL:LEG_OBS_LEG] = np.arange(HULL_START, HULL_START + HULL_DIM)
    idx[:, LEG_OBS_LEG:LEG_OBS_LIDAR] = leg_start(np.arange(legs))[:, None] + np.arange(LEG_DIM)
    idx[:, LEG_OBS_LIDAR:] = lidar_start(legs) + np.arange(LIDAR_DIM)
    return idx


# -- names -------------------------------------------------------------------------------------------
HULL_NAMES = ("hull_angle", "hull_angvel", "hull_vx", "hull_vy")
LEG_NAMES = ("hip_angle", "hip_speed", "knee_angle", "knee_speed", "contact")
LIDAR_NAMES = tuple(f"lidar{i}" for i in range(LIDAR_DIM))
JOINT_NAMES = ("hip", "knee")
LEG_INPUT_NAMES = ("clock", *HULL_NAMES, *LEG_NAMES, *LIDAR_NAMES, "side")


def input_names(dimx: bool, legs: int) -> list[str]:
    """Readable name of every policy input s0, s1, ... (leg-centric with Dim-X, else the global obs)."""
    if dimx:
        return list(LEG_INPUT_NAMES)
    return ["clock", *HULL_NAMES, *(f"{n}_{i}" for i in range(legs) for n in LEG_NAMES), *LIDAR_NAMES]


def action_names(dimx: bool, legs: int) -> list[str]:
    """Readable name of every policy output (hip/knee with Dim-X, hip_i/knee_i without)."""
    if dimx:
        return list(JOINT_NAMES)
    return [f"{j}_{i}" for i in range(legs) for j in JOINT_NAMES]


HULL_RANGES = ((-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0))
LEG_RANGES = ((-1.5, 1.5), (-1.5, 1.5), (-0.5, 2.5), (-1.5, 1.5), (0.0, 1.0))
LIDAR_RANGE = (0.0, 1.0)


def input_ranges(dimx: bool, legs: int) -> list[tuple[float, float]]:
    """A box around the values each policy input takes while walking (the clock: [-1, 1]).

    Hull values are the stock scaled readings (an upright walker stays well inside [-1, 1]), joint
    angles in radians (the knee reading is offset by +1), speeds relative to the motor limit,
    contact 0/1, lidar fractions. The exporter's float32 check samples this box.
    """
    per_leg = list(LEG_RANGES)
    legs_part = per_leg if dimx else per_leg * legs
    return [(-1.0, 1.0), *HULL_RANGES, *legs_part, *([LIDAR_RANGE] * LIDAR_DIM), *([(-1.0, 1.0)] if dimx else [])]


def input_group(name: str) -> str:
    """clock / side / hull / leg / lidar: the sensor an input comes from."""
    if name in ("clock", "side"):
        return name
    if name.startswith("hull"):
        return "hull"
    return "lidar" if name.startswith("lidar") else "leg"


# -- checks ------------------------------------------------------------------------------------------
def check_legs(legs: Any) -> int:
    """The leg count, or a FspgenError saying why it is impossible."""
    if isinstance(legs, bool) or not isinstance(legs, (int, np.integer)):
        raise FspgenError(f"legs must be an integer, got {shown(legs)}")
    if legs < 2 or legs > MAX_LEGS or legs % 2:
        raise FspgenError(f"legs must be an even number from 2 to {MAX_LEGS}, got {legs}")
    return int(legs)


def check_period(period: Any) -> int:
    if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 2:
        raise FspgenError(f"period must be a whole number of steps >= 2, got {shown(period)}")
    return int(period)


# -- clock -------------------------------------------------------------------------------------------
def omega(period: int) -> float:
    return 2 * math.pi / period


def period_from_omega(value: Any) -> int:
    """The integer period P with omega = 2*pi/P, or a FspgenError if there is none."""
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise FspgenError(f"omega must be a positive number, got {shown(value)}")
    period = round(2 * math.pi / value)
    if period > MAX_PERIOD:
        raise FspgenError(f"omega must be at least 2*pi/{MAX_PERIOD} (a clock period of at most {MAX_PERIOD} steps), "
                          f"got {shown(value)}")
    if period < 2 or abs(omega(period) - value) > 1e-9 * value:
        raise FspgenError(f"omega must be 2*pi/P for a whole number of steps P, got {shown(value)}")
    return period


def clock_angle(t: Any, period: int) -> Any:
    """omega * (t mod P): the clock's angle at step t, exact for every t (scalars or arrays)."""
    return omega(period) * (t % period)


def clock(t: int, period: int) -> float:
    """obs[CLOCK] at step t."""
    return math.sin(clock_angle(t, period))


# -- finish rule -------------------------------------------------------------------------------------
ACTION_LOW, ACTION_HIGH = -1.0, 1.0


def finish(values: np.ndarray) -> np.ndarray:
    """The last step in every backend: NaN -> 0, then clip to [-1, 1] (the infinities saturate)."""
    values = np.where(np.isnan(values), 0.0, values)
    return np.clip(values, ACTION_LOW, ACTION_HIGH)


def finish_scalar(v: float) -> float:
    if v != v:  # NaN
        return 0.0
    return ACTION_LOW if v < ACTION_LOW else ACTION_HIGH if v > ACTION_HIGH else v


class PolicyShape:
    """The sizes every kind of policy derives from its ``legs``, ``dimx`` and ``period`` (symbolic
    ``Policy`` and ``NNPolicy`` both): one definition, so the two kinds cannot disagree."""

    legs: int
    dimx: bool
    period: int

    @property
    def omega(self) -> float:
        return omega(self.period)

    @property
    def input_dim(self) -> int:
        """Inputs the policy's expressions read: the leg-centric 21 (the side included) with Dim-X, else all
        (a network reads the 20 of the leg row: ``NNPolicy`` says so)."""
        return LEG_INPUT_DIM if self.dimx else obs_dim(self.legs)

    @property
    def output_dim(self) -> int:
        """Outputs it computes: one leg's joints with Dim-X (applied to every leg), else every joint."""
        return LEG_ACT_DIM if self.dimx else act_dim(self.legs)

    @property
    def obs_dim(self) -> int:
        return obs_dim(self.legs)

    @property
    def act_dim(self) -> int:
        return act_dim(self.legs)
