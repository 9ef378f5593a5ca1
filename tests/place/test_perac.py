"""PerAc place–action association and the goal-direction teacher (groups/motor)."""
import math

import numpy as np
import pytest

from neurosim.testing import drive

MOD = {"type": "modulation"}


def _perac(readout, tau=0.5):
    places = np.zeros(4, np.float32)
    winner = np.zeros(1, np.int64)
    direction = np.zeros(1)
    learn = np.zeros(1, np.float32)
    h = drive("motor.perac", {"readout": readout, "population_threshold": tau, "speed": 0.3},
              {"places": [places], "winner": [winner], "direction": [direction], "learn": [learn]},
              links={"learn": MOD})
    return h, places, winner, direction, learn


def test_perac_learns_one_action_per_place_and_reads_the_winner():
    h, places, winner, direction, learn = _perac("winner")
    h.step()
    np.testing.assert_array_equal(h.out["action"], [0.0, 0.0])          # nothing learned: stay
    learn[0] = 1
    for k, psi in enumerate([0.0, math.pi / 2, math.pi]):
        winner[0] = k
        direction[0] = psi
        h.step()
    learn[0] = 0
    places[:] = [0.2, 0.9, 0.5, 0.95]                                   # cell 3 never learned
    h.step()
    assert h.out["place"][0] == 1
    assert h.out["action"][0] == pytest.approx(math.pi / 2) and h.out["action"][1] == 0.3


def test_perac_population_vector():
    h, places, winner, direction, learn = _perac("population", tau=0.5)
    learn[0] = 1
    for k, psi in enumerate([0.0, math.pi / 2, math.pi]):
        winner[0] = k
        direction[0] = psi
        h.step()
    learn[0] = 0
    places[:] = [1.0, 0.8, 0.3, 0.0]
    h.step()
    # weights [P − 0.5·max]⁺ = [0.5, 0.3, 0]: vector (0.5, 0.3)
    np.testing.assert_allclose(h.out["vector"], [0.5, 0.3], atol=1e-9)
    assert h.out["action"][0] == pytest.approx(math.atan2(0.3, 0.5))
    h2, places2, winner2, direction2, learn2 = _perac("population", tau=0.0)
    h2.group.actions[:] = h.group.actions
    h2.group.learned[:] = h.group.learned
    places2[:] = [1.0, 0.8, 0.3, 0.0]
    h2.step()
    np.testing.assert_allclose(h2.out["vector"], [1.0 - 0.3, 0.8], atol=1e-7)


def test_goal_direction():
    pose = np.array([1.0, 1.0, 0.3])
    h = drive("motor.goal_direction", {"goal": [2.0, 2.0]}, {"pose": [pose]})
    h.step()
    assert h.out["direction"][0] == pytest.approx(math.pi / 4)
    assert h.out["distance"][0] == pytest.approx(math.sqrt(2))
    pose[:2] = [3.0, 2.0]
    h.step()
    assert h.out["direction"][0] == pytest.approx(math.pi)
