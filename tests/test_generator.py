"""The generator's probabilities are exact, its samples obey every constraint."""

import itertools

import torch

from fspgen.train.generator import GeneratorConfig, PolicyGenerator
from fspgen.symbolic import Library, Program
from fspgen.symbolic.tokens import arity


def _valid_prefix_sequences(tokens, max_len):
    """All complete prefix expressions over ``tokens`` of length <= max_len (brute force)."""
    out = []
    for n in range(1, max_len + 1):
        for seq in itertools.product(tokens, repeat=n):
            need = 1
            ok = True
            for k, t in enumerate(seq):
                need += arity(t) - 1
                if need == 0 and k != n - 1:
                    ok = False
                    break
            if ok and need == 0:
                out.append(list(seq))
    return out


def test_probabilities_sum_to_one_over_all_programs():
    torch.manual_seed(0)
    lib = Library(n_inputs=2, operators=("add", "sin"), constants=("1.0",))
    cfg = GeneratorConfig(hidden=8, min_len=1, max_len=4, soft_len=2.0, soft_scale=1.0)
    gen = PolicyGenerator(lib, 2, cfg)
    singles = _valid_prefix_sequences(lib.tokens, cfg.max_len)
    pairs = [[a, b] for a in singles for b in singles]
    with torch.no_grad():
        lp, _ = gen.log_prob(gen.encode(pairs))
    p = lp.exp()
    # constrained-away programs get probability 0; the rest sum to exactly 1
    assert abs(p.sum().item() - 1.0) < 1e-4
    # and every program with positive probability obeys the constraints
    for pol, prob in zip(pairs, p.tolist()):
        if prob > 1e-12:
            for expr in pol:
                assert any(t.startswith("s") for t in expr)


def test_sampled_log_probs_and_entropies_match_teacher_forcing():
    torch.manual_seed(1)
    gen = PolicyGenerator(Library(n_inputs=20), 2)
    s = gen.sample(64)
    lp, ent = gen.log_prob(s.ids)
    assert torch.allclose(lp, s.log_prob) and torch.allclose(ent, s.entropy)


def test_samples_obey_constraints():
    torch.manual_seed(2)
    cfg = GeneratorConfig(min_len=4, max_len=12)
    gen = PolicyGenerator(Library(n_inputs=20), 2, cfg)
    s = gen.sample(500)
    for pol in s.tokens:
        Program.from_lists(pol, 20)
        for expr in pol:
            assert 4 <= len(expr) <= 12
            assert any(t.startswith("s") for t in expr)
            for a, b in zip(expr, expr[1:]):
                assert (a, b) not in {("exp", "log"), ("log", "exp")}
    # no trig below trig
    for pol in s.tokens:
        for expr in pol:
            prog = Program.from_lists([expr], 20).trees[0]
            for node in prog.walk():
                if node.name in ("sin", "cos"):
                    assert not any(n.name in ("sin", "cos") for c in node.children for n in c.walk())


def test_seeded_sampling_is_reproducible():
    torch.manual_seed(3)
    g = PolicyGenerator(Library(n_inputs=20), 2)
    a = g.sample(10, generator=torch.Generator().manual_seed(5)).tokens
    b = g.sample(10, generator=torch.Generator().manual_seed(5)).tokens
    c = g.sample(10, generator=torch.Generator().manual_seed(6)).tokens
    assert a == b and a != c
