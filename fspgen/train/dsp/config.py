"""DSP's settings: FSP's generator and search, per dimension, plus the anchor."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import at_least, option
from ..fsp.config import FSPConfig
from ..nn.config import parse_widths


@dataclass
class DSPConfig(FSPConfig):
    """DSP: the FSP generator with one expression, dimension by dimension, beside a TD3 anchor."""

    anchor: str = option("", "run directory (or NN policy file) of an nn / nn-dimx run to use as the anchor; "
                         "empty: train one first, with --anchor-timesteps", fixed=True)
    anchor_timesteps: int = option(20000, "TD3 steps of the anchor trained when --anchor is not given", fixed=True)
    anchor_net: str = option("400,300", "hidden widths of the anchor trained when --anchor is not given "
                             "(rl-zoo's TD3)", fixed=True)

    def check(self) -> None:
        super().check()
        at_least(self, 1, "anchor_timesteps")
        parse_widths(self.anchor_net, "--anchor-net")
