"""Scripted scoop on a kinematic stand-in (no physics): phases, and recovery from torque-limit stalls."""

from collections.abc import Callable

import numpy as np

from prpd_core.contract import ACTION_MAX
from prpd_core.sim.scripted import APPROACH, DESCEND, HOLD, LIFT, SLIDE, ScriptedScoop

Hold = Callable[[int, np.ndarray, np.ndarray], np.ndarray]
"""(phase, reached pose (4,), step (4,)) -> the step the torque limit lets through."""


def free(phase: int, pose: np.ndarray, step: np.ndarray) -> np.ndarray:
    return step


def run(hold: Hold, steps: int = 128) -> tuple[ScriptedScoop, list[int]]:
    """One environment, rock at the origin; the reached pose follows the action unless ``hold`` stops it."""
    policy = ScriptedScoop(1)
    pose = np.array([-0.15, 0.0, 0.06, 0.0])
    phases = []
    for _ in range(steps):
        obs = np.concatenate([[0.0, 0.0, 0.0, 0.0], pose])[None]
        action = policy.act(obs)[0]
        phases.append(int(policy.phase[0]))
        pose = pose + hold(int(policy.phase[0]), pose, action * ACTION_MAX)
    return policy, phases


def test_without_stalls_the_script_runs_through_to_hold_without_recoveries():
    policy, phases = run(free)
    assert phases[-1] == HOLD and phases == sorted(phases)
    assert policy.retreat[0] == policy.deepen[0] == policy.forward[0] == 0.0
    assert np.isclose(policy.lift_pitch[0], policy.curl_pitch)


def test_tines_landing_on_the_rock_approach_again_from_further_back():
    def hold(phase: int, pose: np.ndarray, step: np.ndarray) -> np.ndarray:
        on_rock = phase == DESCEND and pose[0] > -0.19 and pose[2] + step[2] < 0.0
        return np.where([False, False, on_rock, False], 0.0, step)

    policy, phases = run(hold)
    assert policy.retreat[0] > 0 and APPROACH in phases[phases.index(DESCEND):]
    assert phases[-1] == HOLD


def test_tines_pushing_the_rocks_side_go_deeper_and_slide_again():
    def hold(phase: int, pose: np.ndarray, step: np.ndarray) -> np.ndarray:
        blocked = pose[2] > -0.06 and pose[0] + step[0] > -0.12
        return np.where([blocked, False, False, False], 0.0, step)

    policy, phases = run(hold)
    first_slide = phases.index(SLIDE)
    assert policy.deepen[0] > 0 and DESCEND in phases[first_slide:]
    assert phases[-1] == HOLD


def test_a_lift_held_by_the_wall_curls_back_and_moves_forward():
    def hold(phase: int, pose: np.ndarray, step: np.ndarray) -> np.ndarray:
        wedged = phase == LIFT and pose[3] < -0.4
        return np.where([wedged, False, wedged, False], 0.0, step)

    policy, phases = run(hold)
    assert policy.forward[0] > 0 and policy.lift_pitch[0] > policy.curl_pitch
    assert phases[-1] == HOLD
