"""The seed streams of a run: which terrains each kind of rollout runs on.

Every terrain seed of a run is drawn from ``numpy.random.SeedSequence([seed, stream, ...])``, one stream per
purpose, so that training, the held-out screen, the confirmation, ARS and the audit never share a terrain
and adding episodes to one purpose does not move another's. The search's own training terrains are
``SeedSequence(seed)`` itself; evaluation (``fspgen eval``) uses seeds from ``spec.EVAL_SEED`` on.
"""

from enum import IntEnum


class Stream(IntEnum):
    SCREEN = 1        # the held-out screen (and the NN trainer's validation)
    ARS_TERRAIN = 2   # an ARS step's terrains: [seed, 2, fit, step] (the linear trainer: [seed, 2, step])
    ARS_NOISE = 3     # an ARS fitter's perturbations: [seed, 3, fit]
    CONFIRM = 4       # the confirmation of would-be bests
    AUDIT = 5         # the audit's fresh terrains
    EFFECT = 6        # the rollout on which the polish measures its numbers' effects (--fit-scale effect)
    START = 7         # the rollouts that measure a --start-from law's inputs before ARS moves it (linear)
