"""``fspgen.Policy``: policy.json (DESIGN.md contract 3) read, validated, written and run.

Every command that reads a policy goes through ``Policy.load``, so a malformed
file is refused the same way everywhere: a FspgenError whose message names the
field and the reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .dimx import DimX
from .envelope import PolicyFile, check_phases, policy_from_dict, read_dimx, read_env_fields, register
from .errors import FspgenError, shown
from .reading import MAX_POLICY_BYTES, decode_utf8, load_json_file, parse_json, read_bounded
from .spec import DEFAULT_PERIOD, SIDE, check_legs
from .symbolic import Program, compile_program

FORMAT = "fspgen-policy"
VERSION = 1
_FIELDS = {"format", "version", "env", "dimx", "expressions", "meta"}


@register
@dataclass
class Policy(PolicyFile):
    """A multi-expression symbolic policy for one walker, with or without Dim-X."""

    legs: int
    expressions: list[list[str]]
    dimx: bool = True
    phases: Sequence[float] | None = None
    period: int = DEFAULT_PERIOD
    torque_cost: str = "sum"
    meta: dict[str, Any] = field(default_factory=dict)

    FORMAT = FORMAT
    MAX_BYTES = MAX_POLICY_BYTES

    def __post_init__(self) -> None:
        self.legs = check_legs(self.legs)
        if self.dimx:
            self.phases = check_phases([0.0] * self.legs if self.phases is None else self.phases, self.legs)
        n_in, n_out = self.input_dim, self.output_dim
        if len(self.expressions) != n_out:
            what = "leg-level actions (hip, knee)" if self.dimx else f"actions of the {self.legs}-leg walker"
            raise FspgenError(f"expressions: {len(self.expressions)} expressions, need {n_out} ({what})")
        self.program = Program.from_lists(self.expressions, n_in)
        self.expressions = [list(e) for e in self.program.expressions]
        self._dimx = DimX(self.legs, self.period, self.phases, side=True) if self.dimx else None
        self._vector = compile_program(self.program, "numpy")
        # a global policy reads one row a step: scalar Python beats numpy's per-call overhead ~50x at 64 outputs
        self._row = None if self.dimx else compile_program(self.program, "math")

    # -- shape ------------------------------------------------------------------------------------
    @property
    def reads_side(self) -> bool:
        """Whether a Dim-X policy's expressions read the side input ``s20`` (``spec.SIDE``)."""
        side = f"s{SIDE}"
        return self.dimx and any(tok == side for e in self.expressions for tok in e)

    # -- behaviour --------------------------------------------------------------------------------
    def program_rows(self, obs: np.ndarray, t: int) -> np.ndarray:
        """The rows the expressions read at step t: the raw observation (one row), or with Dim-X one leg-centric
        row per leg (each with its phased clock)."""
        obs = np.asarray(obs, dtype=np.float64)
        return obs[None, :] if self._dimx is None else self._dimx.leg_obs(obs, t)

    def act(self, obs: np.ndarray, t: int) -> np.ndarray:
        """Global action (2N,) for the raw env observation at step t."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape != (self.obs_dim,):
            raise FspgenError(f"observation must have shape ({self.obs_dim},), got {obs.shape}")
        if self._dimx is None:
            return np.array(self._row(obs.tolist()), dtype=np.float64)
        return DimX.global_action(self._vector(self._dimx.leg_obs(obs, t)))

    # -- policy.json ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, **self.envelope(), "expressions": self.expressions,
                "meta": self.meta}

    @classmethod
    def from_dict(cls, doc: Any) -> "Policy":
        if not isinstance(doc, dict):
            raise FspgenError("policy: top level must be a JSON object")
        if doc.get("format") != FORMAT:
            raise FspgenError(f"format: expected {FORMAT!r}, got {shown(doc.get('format'))}")
        if doc.get("version") != VERSION:
            raise FspgenError(f"version: unsupported version {shown(doc.get('version'))}, this fspgen reads {VERSION}")
        missing = {"env", "dimx", "expressions"} - set(doc)
        if missing:
            raise FspgenError(f"{sorted(missing)[0]}: required field is missing")
        unknown = set(doc) - _FIELDS
        if unknown:
            raise FspgenError(f"{sorted(unknown)[0]}: unknown field")
        legs, period, torque_cost = read_env_fields(doc)
        dimx, phases = read_dimx(doc, legs)
        meta = doc.get("meta", {})
        if not isinstance(meta, dict):
            raise FspgenError("meta: must be an object")
        exprs = doc["expressions"]
        if not isinstance(exprs, list) or not all(isinstance(e, list) for e in exprs):
            raise FspgenError("expressions: must be a list of token lists")
        return cls(legs=legs, expressions=exprs, dimx=dimx, phases=phases,
                   period=period, torque_cost=torque_cost, meta=meta)

    @classmethod
    def load(cls, path: str | Path) -> "Policy":  # a policy.json only (``load_policy``: any kind)
        """Read and validate a policy.json (bounded, strict UTF-8 JSON: see ``reading.py``)."""
        doc = load_json_file(path)
        try:
            return cls.from_dict(doc)
        except FspgenError as err:
            raise FspgenError(f"{path}: {err}") from None


def load_policy(path: str | Path):
    """A policy file of any registered kind (``envelope.FORMATS``: policy.json's ``Policy``, a network's
    ``NNPolicy``), by its ``format``; each kind's own size bound (``MAX_BYTES``) holds."""
    return parse_policy(read_policy_bytes(path), str(path))


def read_policy_bytes(path: str | Path) -> bytes:
    """A policy file's bytes, bounded by the largest kind's ``MAX_BYTES`` (``parse_policy`` checks its own kind's),
    for a caller that keeps the file as it is (an adopted experiment cell) and parses it once."""
    import importlib

    from .envelope import FORMATS

    importlib.import_module(".nn_policy", __package__)  # registers the network format
    return read_bounded(path, max(k.MAX_BYTES for k in FORMATS.values()), "policy file")


def parse_policy(data: bytes, where: str):
    """The policy of any registered kind in ``data`` (a policy file's bytes, as ``read_policy_bytes`` gives them)."""
    from .envelope import format_kind

    doc = parse_json(decode_utf8(data, where), where)
    kind = format_kind(doc) if isinstance(doc, dict) else None
    try:
        if kind is not None and len(data) > kind.MAX_BYTES:
            raise FspgenError(f"{len(data)} bytes; a {kind.FORMAT} file may have at most {kind.MAX_BYTES}")
        return policy_from_dict(doc)
    except FspgenError as err:
        raise FspgenError(f"{where}: {err}") from None
