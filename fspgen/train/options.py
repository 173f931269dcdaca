"""Settings several methods share, declared once: the walker a method trains for, and its held-out judge.

A method's config composes these parts (``class FSPConfig(WalkerConfig, HeldOutConfig, TrainConfig)``), so a
flag shared by methods has one default, one help text and one check, and ``fspgen train --help`` shows each
part as a group of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..dimx import PATTERNS
from ..errors import FspgenError
from ..policy import Policy
from ..spec import DEFAULT_PERIOD, MAX_PERIOD, SIDE, TORQUE_COST_HELP, TORQUE_COSTS, TRAINING_TORQUE_COST
from .config import at_least, option
from .objectives import CONFIRM_EPISODES, CONFIRM_HELP


DEFAULT_PHASES = "alternating"


@dataclass
class WalkerConfig:
    """Walker: the clock and phases the policy gets, and the reward's torque charge."""

    phases: str = option(DEFAULT_PHASES, f"Dim-X phases: a pattern ({', '.join(PATTERNS)}), comma-separated radians, "
                         "or (FSP) 'learn'", fixed=True)
    period: int = option(DEFAULT_PERIOD, "clock period in steps", fixed=True)
    torque_cost: str = option(TRAINING_TORQUE_COST, TORQUE_COST_HELP, choices=TORQUE_COSTS, fixed=True)
    side: bool | None = option(None, "Dim-X: offer each leg its side, s20 = cos(phi_i) (+1/-1 on the alternating "
                               "gait's two legs), so one shared law can hold the legs of a pair differently "
                               "(default: off; on in FSP w/ Dim-X's 2- and 4-leg recipes, TWO_LEG_RECIPE and "
                               "FOUR_LEG_RECIPE in train/fsp/config.py)",
                               fixed=True)

    def leg_defaults(self) -> dict:
        return super().leg_defaults() | {"side": False}  # type: ignore[misc]  (the next part of the composed config)

    def check(self) -> None:
        super().check()  # type: ignore[misc]  (the next part of the composed config)
        at_least(self, 2, "period")
        if self.side and not self.dimx:
            raise FspgenError(f"--side applies to Dim-X methods only (a global law reads every leg's joints and "
                              f"tells the legs apart; --method {self.method})")
        if not self.dimx and self.phases != DEFAULT_PHASES:
            raise FspgenError(f"--phases applies to Dim-X methods only (--method {self.method} gives the legs no "
                              "phases)")
        if self.period > MAX_PERIOD:
            raise FspgenError(f"--period must be at most {MAX_PERIOD} steps, got {self.period}")


@dataclass
class HeldOutConfig:
    """Held-out judge: the episodes that pick the policy a user gets (``train/selection.py``)."""

    validate_episodes: int = option(8, "held-out full episodes that pick the best policy", fixed=True)
    confirm_episodes: int = option(CONFIRM_EPISODES, CONFIRM_HELP, fixed=True)
    stall_steps: int = option(100, "end a training episode after this many steps without 0.1 m of progress "
                              "(0: never)")

    def check(self) -> None:
        super().check()  # type: ignore[misc]
        at_least(self, 0, "validate_episodes", "confirm_episodes", "stall_steps")


def read_start_policy(path: str, legs: int, dimx: bool, period: int, flag: str = "--start-from",
                      side: bool = False) -> Policy:
    """``--start-from``'s (or ``flag``'s) policy, read and checked against the run (its legs, Dim-X, side and clock).

    A Dim-X policy given to a global run is un-shared (each leg an exact copy, ``fspgen/unshare.py``), so the
    run can tune the legs apart and read one leg's joints in another's law."""
    policy = Policy.load(path)
    if policy.reads_side and dimx and not side:
        raise FspgenError(f"{flag} {path}: the policy reads the side input s{SIDE}; train with --side")
    if policy.dimx and not dimx and policy.legs == legs:
        from ..unshare import unshare

        policy = unshare(policy)
    if policy.legs != legs or policy.dimx != dimx:
        kind = "a Dim-X" if policy.dimx else "a global"
        raise FspgenError(f"{flag} {path}: {kind} policy for {policy.legs} legs; this run trains "
                          f"{legs} legs {'with' if dimx else 'without'} Dim-X")
    if policy.period != period:  # its clock shapes the gait (the torque charge is the run's choice)
        raise FspgenError(f"{flag} {path}: its clock period is {policy.period} steps, the run's "
                          f"{period} (--period)")
    return policy
