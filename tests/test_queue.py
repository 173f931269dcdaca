"""The search's priority queue (the best distinct structures, trained on) and the polish trials."""

import csv

import numpy as np

from fspgen.train.queue import PriorityQueue
from test_train import TINY


def test_queue_keeps_the_best_distinct_structures():
    q = PriorityQueue(2)
    a, a_swapped, b, c = [["add", "s0", "s1"]], [["add", "s1", "s0"]], [["s2"]], [["sin", "s0"]]
    q.push([a, b], ["alternating"] * 2, np.array([1.0, 3.0]))
    q.push([a_swapped, c], ["alternating"] * 2, np.array([5.0, np.nan]))  # the same policy as a, spelt otherwise
    assert [(e.score, e.tokens) for e in q.entries] == [(5.0, a_swapped), (3.0, b)]
    q.push([c], ["alternating"], np.array([2.0]))                          # not good enough
    assert [e.score for e in q.entries] == [5.0, 3.0]
    q.push([b], ["in_phase"], np.array([4.0]))                             # another phase: another policy
    assert [(e.score, e.pattern) for e in q.entries] == [(5.0, "alternating"), (4.0, "in_phase")]
    r = PriorityQueue(2)
    r.restore(q.state())
    assert r.entries == q.entries
    empty = PriorityQueue(0)
    empty.push([a], ["alternating"], np.array([1.0]))
    assert empty.entries == []


def test_queue_changes_the_search(tmp_path, cli):
    """The queue's term is in the first step's loss already. (Its resume is test_resume's: the queue is on
    by default, and a run killed at five moments must reproduce the uninterrupted one's rows.)"""
    plain, queued = tmp_path / "plain", tmp_path / "queued"
    assert cli("train", *TINY, "--iterations", "1", "--pq-size", "0", "-o", str(plain)).returncode == 0
    assert cli("train", *TINY, "--iterations", "1", "--pq-weight", "5", "-o", str(queued)).returncode == 0

    def losses(d):
        return [row["loss"] for row in csv.DictReader((d / "metrics.csv").open())]

    assert losses(plain) != losses(queued)
    r = cli("train", *TINY, "--pq-size", "-1", "-o", str(tmp_path / "bad"))
    assert r.returncode == 2 and "--pq-size" in r.stderr


def test_polish_tries_several_structures_then_goes_on_with_one(tmp_path, cli):
    import torch

    from test_train import BASE
    out = tmp_path / "run"
    r = cli("train", *BASE, "--iterations", "3", "--fit-top", "0", "--validate-top", "2",
            "--polish-steps", "4", "--validate-every", "1", "--polish-structures", "2",
            "-o", str(out))
    assert r.returncode == 0, r.stderr
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    scores = [c["validation_score"] for c in state["search"]["contenders"]]
    assert len(scores) == 2 and scores == sorted(scores, reverse=True)
    polish = state["polish"]
    assert polish["steps"] == 4 and len(polish["runs"]) == 1  # 1 + 1 trial steps, then the winner
    assert state["context"]["fits"] == 2 and polish["runs"][0]["id"] in (1, 2)  # a fitter per trial, one kept
    rows = [row for row in csv.DictReader((out / "metrics.csv").open()) if row["phase"] == "polish"]
    assert len(rows) == 4 and all(row["fit_validation_distance"] != "" for row in rows)
