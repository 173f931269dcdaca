"""Neural-network policies (``--method nn``, ``nn-dimx``): one JSON file, read, validated, run.

Format (``"format": "fspgen-nn-policy"``, version 1), beside policy.json's ``env`` and ``dimx``::

    "network": {"input": "global" | "leg", "hidden_activation": "relu", "output_activation": "tanh",
                "layers": [{"in": 25, "out": 400, "weight": "<base64>", "bias": "<base64>"}, ...]}

Weights are little-endian float32, row-major ``(out, in)``, base64-encoded: exact, compact, and
nothing to unpickle. ``input: global`` reads the raw observation (its clock is ``obs[0]``);
``input: leg`` is the Dim-X actor: the same MLP on every leg's 20-value leg-centric row (its
phase-shifted clock included), giving that leg's hip and knee. The output is ``tanh``, so actions
lie in [-1, 1] as the environment expects; the finish rule still applies.
"""

from __future__ import annotations

import base64
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import spec
from .dimx import DimX
from .envelope import PolicyFile, check_phases, read_dimx, read_env_fields, register
from .errors import FspgenError, shown
from .spec import DEFAULT_PERIOD, check_legs

FORMAT = "fspgen-nn-policy"
VERSION = 1
MAX_NN_BYTES = 64 << 20
MAX_WIDTH = 4096


def _encode(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def _decode(text: Any, count: int, where: str) -> np.ndarray:
    if not isinstance(text, str):
        raise FspgenError(f"{where}: must be a base64 string")
    try:
        raw = base64.b64decode(text.encode("ascii"), validate=True)
    except (ValueError, UnicodeEncodeError):
        raise FspgenError(f"{where}: not valid base64") from None
    if len(raw) != 4 * count:
        raise FspgenError(f"{where}: {len(raw) // 4} float32 values, need {count}")
    values = np.frombuffer(raw, dtype="<f4").astype(np.float64)
    if not np.all(np.isfinite(values)):
        raise FspgenError(f"{where}: holds a non-finite weight")
    return values


@register
@dataclass
class NNPolicy(PolicyFile):
    """An MLP actor for one walker, on the global observation or (Dim-X) on every leg."""

    legs: int
    weights: list[np.ndarray]            # (out, in) per layer
    biases: list[np.ndarray]
    dimx: bool = False
    phases: list[float] | None = None
    period: int = DEFAULT_PERIOD
    torque_cost: str = spec.TRAINING_TORQUE_COST
    meta: dict[str, Any] = field(default_factory=dict)

    FORMAT = FORMAT
    MAX_BYTES = MAX_NN_BYTES
    JSON_INDENT = None  # base64 weight tables: indentation would only add bytes

    def __post_init__(self) -> None:
        self.legs = check_legs(self.legs)
        if self.dimx:
            self.phases = check_phases([0.0] * self.legs if self.phases is None else self.phases, self.legs)
        if not self.weights or len(self.weights) != len(self.biases):
            raise FspgenError("network.layers: need at least one layer, each with a weight and a bias")
        width = self.input_dim
        for k, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or w.shape[1] != width or b.shape != (w.shape[0],):
                raise FspgenError(f"network.layers[{k}]: shape {w.shape} does not follow the previous width {width}")
            width = w.shape[0]
        if width != self.output_dim:
            raise FspgenError(f"network: the last layer has {width} outputs, need {self.output_dim}")
        self._dimx = DimX(self.legs, self.period, self.phases) if self.dimx else None

    # -- shape ------------------------------------------------------------------------------------
    @property
    def parameters(self) -> int:
        return sum(w.size + b.size for w, b in zip(self.weights, self.biases))

    # -- behaviour --------------------------------------------------------------------------------
    def forward(self, x: np.ndarray, dtype: type = np.float64) -> np.ndarray:
        """(rows, input_dim) -> (rows, output_dim): ReLU hidden layers, tanh output, computed in ``dtype``
        (float32: what the C export computes, for its fidelity check).

        The rule for a non-finite sensor, the same in the C and Python exports: ReLU passes only values above 0
        (NaN gives 0, as the exports' ``v > 0 ? v : 0`` does), tanh keeps NaN, and the action finish maps NaN
        to 0 (an infinity saturates)."""
        x = np.asarray(x, dtype=dtype)
        zero = dtype(0)
        with np.errstate(invalid="ignore", over="ignore"):
            for k, (w, b) in enumerate(zip(self.weights, self.biases)):
                x = x @ w.astype(dtype, copy=False).T + b.astype(dtype, copy=False)
                x = np.tanh(x) if k == len(self.weights) - 1 else np.where(x > zero, x, zero)
        return x

    def act(self, obs: np.ndarray, t: int) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape != (self.obs_dim,):
            raise FspgenError(f"observation must have shape ({self.obs_dim},), got {obs.shape}")
        if self._dimx is None:
            return spec.finish(self.forward(obs[None, :])[0])
        return spec.finish(DimX.global_action(self.forward(self._dimx.leg_obs(obs, t))))

    @property
    def input_dim(self) -> int:
        """A network reads the 20-value leg row with Dim-X (no side input: the TD3 actor's width), else all."""
        return spec.LEG_OBS_DIM if self.dimx else self.obs_dim

    # -- the file ---------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, **self.envelope(),
                "network": {"input": "leg" if self.dimx else "global", "hidden_activation": "relu",
                            "output_activation": "tanh",
                            "layers": [{"in": int(w.shape[1]), "out": int(w.shape[0]), "weight": _encode(w),
                                        "bias": _encode(b)} for w, b in zip(self.weights, self.biases)]},
                "meta": self.meta}

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":")).encode()).hexdigest()

    @classmethod
    def from_dict(cls, doc: dict) -> "NNPolicy":
        if doc.get("version") != VERSION:
            raise FspgenError(f"version: unsupported version {shown(doc.get('version'))}, this fspgen reads {VERSION}")
        unknown = set(doc) - {"format", "version", "env", "dimx", "network", "meta"}
        if unknown:
            raise FspgenError(f"{sorted(unknown)[0]}: unknown field")
        legs, period, torque_cost = read_env_fields(doc)
        dimx, phases = read_dimx(doc, legs)
        net = doc.get("network")
        if not isinstance(net, dict) or not isinstance(net.get("layers"), list):
            raise FspgenError("network.layers: must be a list of layers")
        unknown = set(net) - {"input", "hidden_activation", "output_activation", "layers"}
        if unknown:
            raise FspgenError(f"network.{sorted(unknown)[0]}: unknown field")
        if net.get("input") != ("leg" if dimx else "global"):
            raise FspgenError("network.input: must be 'leg' with Dim-X, 'global' without")
        if net.get("hidden_activation", "relu") != "relu" or net.get("output_activation", "tanh") != "tanh":
            raise FspgenError("network: only relu hidden layers and a tanh output are supported")
        weights, biases = [], []
        for k, layer in enumerate(net["layers"]):
            where = f"network.layers[{k}]"
            if not isinstance(layer, dict):
                raise FspgenError(f"{where}: must be an object")
            unknown = set(layer) - {"in", "out", "weight", "bias"}
            if unknown:
                raise FspgenError(f"{where}.{sorted(unknown)[0]}: unknown field")
            n_in, n_out = layer.get("in"), layer.get("out")
            if not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= MAX_WIDTH for v in (n_in, n_out)):
                raise FspgenError(f"{where}: in/out must be whole numbers from 1 to {MAX_WIDTH}")
            weights.append(_decode(layer.get("weight"), n_in * n_out, f"{where}.weight").reshape(n_out, n_in))
            biases.append(_decode(layer.get("bias"), n_out, f"{where}.bias"))
        meta = doc.get("meta", {})
        if not isinstance(meta, dict):
            raise FspgenError("meta: must be an object")
        return cls(legs=legs, weights=weights, biases=biases, dimx=dimx, phases=phases, period=period,
                   torque_cost=torque_cost,
                   meta=meta)
