"""The FSP policy generator: one RNN that samples all n expressions jointly (paper §III-A).

At every step the RNN emits one token for each of the n expressions at once (a
"stack of tokens"). Its input is, per expression, the one-hot previous, parent
and sibling tokens and the dangling count. Log-space priors and constraints are
added to the logits (eq. 5):

* length: at most ``max_len`` tokens (operators are masked when their arguments
  could no longer fit), at least ``min_len`` (terminals masked while they would
  close the expression too early), and a soft prior pulling lengths to ``soft_len``;
* no trig inside trig; no inverse pairs (exp directly under log and vice versa);
* every expression uses an input (constants masked where they would close an
  input-free expression) and no operator gets only constant arguments.

An expression that is complete takes no more tokens; sampling stops when all n
are complete. Log-probabilities and entropies are those of the masked
distributions actually sampled from, so they are exact (tests enumerate a tiny
library to check this).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ..symbolic.tokens import INVERSE_PAIRS, TRIG, Library

NEG = -1e9


@dataclass
class GeneratorConfig:
    hidden: int = 32
    cell: str = "lstm"
    min_len: int = 4
    max_len: int = 30
    soft_len: float = 10.0
    soft_scale: float = 5.0
    token_log_prior: tuple[float, ...] = ()  # per library token, added to the logits (empty: none)


@dataclass
class Samples:
    """A sampled batch: tokens[b][j] is expression j of policy b (token strings)."""

    tokens: list[list[list[str]]]
    ids: np.ndarray          # (B, n, T) token ids, -1 after completion
    log_prob: torch.Tensor   # (B,)
    entropy: torch.Tensor    # (B,) discounted sum over positions and expressions


class _Grammar:
    """Numpy bookkeeping of B×n partial expressions: stacks, parents, siblings, constraints."""

    def __init__(self, lib: Library, cfg: GeneratorConfig, batch: int, n: int) -> None:
        self.lib, self.cfg, self.B, self.n = lib, cfg, batch, n
        tokens = lib.tokens
        self.L = len(tokens)
        self.arity = np.array(lib.arities())
        self.is_trig = np.array([t in TRIG for t in tokens])
        self.is_input = np.array([t.startswith("s") and t[1:].isdigit() for t in tokens])
        self.is_const = (self.arity == 0) & ~self.is_input
        self.inverse = np.zeros((self.L + 1, self.L), dtype=bool)   # [parent, child] forbidden
        for a, b in INVERSE_PAIRS:
            if a in tokens and b in tokens:
                self.inverse[tokens.index(a), tokens.index(b)] = True
        D = cfg.max_len + 1
        self.EMPTY = self.L
        self.stack_tok = np.full((batch, n, D), self.EMPTY)
        self.stack_rem = np.zeros((batch, n, D), dtype=int)
        self.stack_last = np.full((batch, n, D), self.EMPTY)
        self.sp = np.zeros((batch, n), dtype=int)
        self.dangling = np.ones((batch, n), dtype=int)
        self.length = np.zeros((batch, n), dtype=int)
        self.done = np.zeros((batch, n), dtype=bool)
        self.trig_depth = np.zeros((batch, n), dtype=int)
        self.has_input = np.zeros((batch, n), dtype=bool)
        self.prev = np.full((batch, n), self.EMPTY)

    def context(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(prev, parent, sibling) token ids of the *next* token of each expression."""
        b, j = np.indices((self.B, self.n))
        top = np.maximum(self.sp - 1, 0)
        open_ = self.sp > 0
        parent = np.where(open_, self.stack_tok[b, j, top], self.EMPTY)
        full_arity = np.where(open_, self.arity[np.minimum(parent, self.L - 1)], 0)
        second = open_ & (self.stack_rem[b, j, top] < full_arity)
        sibling = np.where(second, self.stack_last[b, j, top], self.EMPTY)
        return self.prev, parent, sibling

    def log_prior(self, t: int) -> np.ndarray:
        """(B, n, L) additive log prior: -1e9 for forbidden tokens, soft length otherwise."""
        cfg = self.cfg
        _, parent, sibling = self.context()
        ar = self.arity[None, None, :]
        dang = self.dangling[..., None]
        prior = np.zeros((self.B, self.n, self.L))
        # length bounds: after this token, dangling' = dangling - 1 + arity must fit in the budget
        too_long = (t + 1 + dang - 1 + ar) > cfg.max_len
        closes = (dang == 1) & (ar == 0)
        too_short = closes & (t + 1 < cfg.min_len)
        forbid = too_long | too_short
        forbid |= (self.trig_depth[..., None] > 0) & self.is_trig[None, None, :]
        forbid |= self.inverse[parent]
        # an expression closing without any input, or an operator with only constant arguments
        forbid |= closes & ~self.has_input[..., None] & self.is_const[None, None, :]
        sib_const = np.where(sibling < self.L, self.is_const[np.minimum(sibling, self.L - 1)], False)
        par_unary = np.where(parent < self.L, self.arity[np.minimum(parent, self.L - 1)] == 1, False)
        forbid |= (sib_const | par_unary)[..., None] & self.is_const[None, None, :]
        prior[forbid] = NEG
        if cfg.token_log_prior:
            prior += np.asarray(cfg.token_log_prior)[None, None, :]
        if cfg.soft_scale > 0:
            over = max(0.0, t - cfg.soft_len) ** 2 / (2 * cfg.soft_scale ** 2)
            under = max(0.0, cfg.soft_len - t) ** 2 / (2 * cfg.soft_scale ** 2)
            prior += np.where(ar > 0, -over, -under)
        return prior

    def push(self, tok: np.ndarray) -> None:
        """Append tok (B, n) to every active expression and update the bookkeeping."""
        active = ~self.done
        b, j = np.nonzero(active)
        tk = tok[b, j]
        a = self.arity[tk]
        self.length[b, j] += 1
        self.dangling[b, j] += a - 1
        self.has_input[b, j] |= self.is_input[tk]
        self.prev[b, j] = tk
        op = a > 0
        ob, oj, ot = b[op], j[op], tk[op]
        self.stack_tok[ob, oj, self.sp[ob, oj]] = ot
        self.stack_rem[ob, oj, self.sp[ob, oj]] = self.arity[ot]
        self.stack_last[ob, oj, self.sp[ob, oj]] = self.EMPTY
        self.sp[ob, oj] += 1
        self.trig_depth[ob, oj] += self.is_trig[ot]
        # a terminal completes a subtree; close every operator it completes
        tb, tj, root = b[~op], j[~op], tk[~op]
        while tb.size:
            has = self.sp[tb, tj] > 0
            self.done[tb[~has], tj[~has]] = True
            tb, tj, root = tb[has], tj[has], root[has]
            top = self.sp[tb, tj] - 1
            self.stack_rem[tb, tj, top] -= 1
            self.stack_last[tb, tj, top] = root
            closed = self.stack_rem[tb, tj, top] == 0
            cb, cj = tb[closed], tj[closed]
            ctok = self.stack_tok[cb, cj, top[closed]]
            self.sp[cb, cj] -= 1
            self.trig_depth[cb, cj] -= self.is_trig[ctok]
            tb, tj, root = cb, cj, ctok


class PolicyGenerator(nn.Module):
    """RNN over stacks of n tokens; ``sample(B)`` returns B multi-expression policies."""

    def __init__(self, lib: Library, n_expressions: int, cfg: GeneratorConfig | None = None) -> None:
        super().__init__()
        self.lib, self.n, self.cfg = lib, n_expressions, cfg or GeneratorConfig()
        self.L = len(lib.tokens)
        if self.cfg.token_log_prior and len(self.cfg.token_log_prior) != self.L:
            raise ValueError(f"token_log_prior has {len(self.cfg.token_log_prior)} entries for {self.L} tokens")
        self.in_dim = n_expressions * (3 * (self.L + 1) + 1)
        rnn = {"lstm": nn.LSTMCell, "gru": nn.GRUCell}[self.cfg.cell]
        self.rnn = rnn(self.in_dim, self.cfg.hidden)
        self.head = nn.Linear(self.cfg.hidden, n_expressions * self.L)

    def _input(self, g: _Grammar) -> torch.Tensor:
        prev, parent, sibling = g.context()
        B, n, W = g.B, g.n, self.L + 1
        x = np.zeros((B, n, 3 * W + 1), dtype=np.float32)
        b, j = np.indices((B, n))
        x[b, j, prev] = 1.0
        x[b, j, W + parent] = 1.0
        x[b, j, 2 * W + sibling] = 1.0
        x[..., -1] = g.dangling / self.cfg.max_len
        return torch.from_numpy(x.reshape(B, -1))

    def _run(self, batch: int, forced: np.ndarray | None, entropy_gamma: float, generator: torch.Generator | None):
        g = _Grammar(self.lib, self.cfg, batch, self.n)
        state = None
        logp = torch.zeros(batch)
        ent = torch.zeros(batch)
        T = self.cfg.max_len
        ids = np.full((batch, self.n, T), -1)
        for t in range(T):
            if g.done.all():
                break
            x = self._input(g)
            state = self.rnn(x, state)
            h = state[0] if isinstance(state, tuple) else state
            logits = self.head(h).view(batch, self.n, self.L)
            logits = logits + torch.from_numpy(g.log_prior(t)).float()
            log_pi = torch.log_softmax(logits, dim=-1)
            active = torch.from_numpy(~g.done)
            if forced is None:
                tok = torch.multinomial(log_pi.exp().view(-1, self.L), 1, generator=generator).view(batch, self.n)
            else:
                tok = torch.from_numpy(np.where(g.done, 0, np.maximum(forced[:, :, t], 0)))
            chosen = log_pi.gather(-1, tok.unsqueeze(-1)).squeeze(-1)
            logp = logp + torch.where(active, chosen, torch.zeros(())).sum(-1)
            step_ent = -(log_pi.exp() * torch.where(log_pi > NEG / 2, log_pi, torch.zeros(()))).sum(-1)
            ent = ent + (entropy_gamma ** t) * torch.where(active, step_ent, torch.zeros(())).sum(-1)
            tok_np = tok.numpy()
            ids[:, :, t] = np.where(g.done, -1, tok_np)
            g.push(tok_np)
        return ids, logp, ent

    def sample(self, batch: int, entropy_gamma: float = 0.7, generator: torch.Generator | None = None) -> Samples:
        ids, logp, ent = self._run(batch, None, entropy_gamma, generator)
        return Samples(self.decode(ids), ids, logp, ent)

    def log_prob(self, ids: np.ndarray, entropy_gamma: float = 0.7) -> tuple[torch.Tensor, torch.Tensor]:
        """Teacher-forced log-probability and entropy of given token ids (B, n, T)."""
        return self._run(ids.shape[0], ids, entropy_gamma, None)[1:]

    def decode(self, ids: np.ndarray) -> list[list[list[str]]]:
        toks = self.lib.tokens
        return [[[toks[k] for k in row if k >= 0] for row in pol] for pol in ids]

    def encode(self, policies: list[list[list[str]]]) -> np.ndarray:
        index = {t: i for i, t in enumerate(self.lib.tokens)}
        ids = np.full((len(policies), self.n, self.cfg.max_len), -1)
        for b, pol in enumerate(policies):
            for j, expr in enumerate(pol):
                ids[b, j, : len(expr)] = [index[t] for t in expr]
        return ids
