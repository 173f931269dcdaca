"""Dim-X layout pinned with hand-computed values."""

import math

import numpy as np
import pytest

from fspgen import FspgenError
from fspgen.dimx import DimX, phase_pattern
from fspgen.spec import LEG_OBS_DIM, SIDE, obs_dim


def test_phase_patterns():
    assert phase_pattern("alternating", 4).tolist() == [0.0, math.pi, 0.0, math.pi]
    assert phase_pattern("wave", 4).tolist() == [0.0, math.pi / 2, math.pi, 3 * math.pi / 2]
    assert phase_pattern("sides", 4).tolist() == [math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2]
    assert phase_pattern([0.1, 0.2], 2).tolist() == [0.1, 0.2]
    with pytest.raises(FspgenError, match="one value per leg"):
        phase_pattern([0.1], 2)
    with pytest.raises(FspgenError, match="unknown phase pattern"):
        phase_pattern("gallop", 2)


def test_leg_centric_observation_layout():
    legs = 4
    obs = np.arange(15 + 5 * legs, dtype=np.float64)  # obs[k] = k
    d = DimX(legs, period=12, phases=[0.0, 1.0, 2.0, 3.0])
    L = d.leg_obs(obs, t=3)
    assert L.shape == (4, 20)
    # leg 2: clock, hull 1..4, its own joints 15..19, lidar 25..34
    assert L[2, 0] == pytest.approx(math.sin(2 * math.pi / 12 * 3 + 2.0))
    assert L[2, 1:5].tolist() == [1, 2, 3, 4]
    assert L[2, 5:10].tolist() == [15, 16, 17, 18, 19]
    assert L[2, 10:20].tolist() == list(range(25, 35))
    assert L[0, 5:10].tolist() == [5, 6, 7, 8, 9]


def test_batched_observations_and_period():
    d = DimX(2, period=10, phases="alternating")
    obs = np.zeros((3, 25))
    L = d.leg_obs(obs, np.array([0, 10, 10 ** 15 + 2]))
    assert L.shape == (3, 2, 20)
    assert L[1, 0, 0] == pytest.approx(0.0, abs=1e-12)
    assert L[2, 1, 0] == pytest.approx(math.sin(2 * math.pi * 2 / 10 + math.pi))


def test_global_action_order():
    per_leg = np.array([[1, 2], [3, 4], [5, 6]])
    assert DimX.global_action(per_leg).tolist() == [1, 2, 3, 4, 5, 6]


def test_sides_on_the_still_clock_tell_each_leg_its_side():
    """The leg identity a shared law needs for an asymmetric gait: +1 / -1, constant over a stock episode."""
    from fspgen.spec import MAX_PERIOD

    d = DimX(4, period=MAX_PERIOD, phases="sides")
    clocks = d.clock(np.arange(1600))
    assert clocks.shape == (1600, 4)
    assert np.allclose(clocks, [1.0, -1.0, 1.0, -1.0], atol=1e-4)


def test_the_side_is_each_leg_s_phase_cosine_after_the_20_values_of_its_row():
    """``side=True`` appends s20 = cos(phi_i) (``spec.leg_side``) to every row; without it the rows are the 20
    values they always were, so runs that do not offer the side simulate what they did before it existed."""
    obs = np.random.default_rng(1).normal(size=obs_dim(4))
    plain, sided = (DimX(4, 60, "alternating", side=s).leg_obs(obs, 7) for s in (False, True))
    assert plain.shape == (4, LEG_OBS_DIM) and sided.shape == (4, LEG_OBS_DIM + 1)
    np.testing.assert_array_equal(sided[:, :LEG_OBS_DIM], plain)
    np.testing.assert_array_equal(sided[:, SIDE], [1.0, -1.0, 1.0, -1.0])
    wave = DimX(4, 60, "wave", side=True).leg_obs(np.stack([obs, obs]), np.array([0, 5]))
    np.testing.assert_array_equal(wave[..., SIDE], np.broadcast_to([math.cos(p) for p in phase_pattern("wave", 4)], (2, 4)))
