"""FSP and FSP with Dim-X (paper §III-C/D): ``config`` holds the settings, ``trainer`` the run."""

from ..registry import MethodInfo
from .config import FSPConfig

_TRAINER = "fspgen.train.fsp.trainer:FSPTrainer"
METHODS = {
    "fsp": MethodInfo("fsp", "FSP on the global observation: 2N expressions", FSPConfig, _TRAINER, {"dimx": False}),
    "fsp-dimx": MethodInfo("fsp-dimx", "FSP with Dim-X: 2 leg-level expressions shared by every leg", FSPConfig,
                           _TRAINER, {"dimx": True}),
}
