"""SBP's entry-point choice and the solution pool, on synthetic data (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status

from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift
from cip_bt.teaching.sbp import SolutionPool, entry_point, phase_of
from cip_bt.testing import SMALL_FROM, SMALL_OBJECT, WIDE_OBJECT, FakeRobot, tick_until_done


@pytest.fixture(scope="module")
def pool():
    """Two solutions: lifting a wide object, and lifting a small one (lifted 4 cm higher)."""
    wide = ActionModel.fit(list(demonstration_and_repetition(grasp_and_lift, width=WIDE_OBJECT)))
    small_trials = [
        t.copy() for t in demonstration_and_repetition(grasp_and_lift, seed=5, width=SMALL_OBJECT)
    ]
    for trial in small_trials:
        trial[:, 2] += np.linspace(0.0, 0.04, len(trial))
    return [wide, ActionModel.fit(small_trials)]


def test_entry_point_is_the_nearest_state_of_another_solution(pool):
    wide, small = pool
    for step in (60, 150, 210):  # moving: every step is a different state
        x = small.mean[step].copy()
        x[0] += 0.001  # a millimetre off
        entry = entry_point(pool, x, exclude=[0])
        assert entry.solution == 1
        assert abs(entry.step - step) <= 3
        assert entry.distance < 1.0
    # among all solutions, a state of the first is its own nearest
    nearest = entry_point(pool, wide.mean[200])
    assert (nearest.solution, nearest.step) == (0, 200)
    with pytest.raises(ValueError, match="no solution to switch to"):
        entry_point(pool, wide.mean[0], exclude=[0, 1])


def _full(model, step, x):
    """sqrt(d^T Sigma^-1 d) at one step, by a linear solve (quaternion on mean's side)."""
    d = x.copy()
    if d[3:7] @ model.mean[step, 3:7] < 0:
        d[3:7] *= -1
    d -= model.mean[step]
    return float(np.sqrt(d @ np.linalg.solve(model.cov[step], d)))


def test_entry_point_weighs_by_the_full_covariance(pool):
    wide, small = pool
    x = small.mean[250].copy()
    x[2] += 0.004
    x[13] -= 0.003
    entry = entry_point(pool, x)
    best = min((_full(m, t, x), i, t) for i, m in enumerate(pool) for t in range(0, m.n_steps, 1))
    assert entry.distance == pytest.approx(best[0], rel=1e-9)
    assert (entry.solution, entry.step) == best[1:]
    # the per-modality distances are those of each modality's block at the entry
    blocks = pool[entry.solution].mahalanobis(entry.step, x)
    assert entry.distances == pytest.approx(blocks)
    # the full covariance counts the cross-modal terms: not the blocks' root sum of squares
    assert entry.distance != pytest.approx(np.sqrt(sum(v * v for v in blocks.values())))


def test_pool_switches_at_the_anomaly_and_finishes_the_alternative(pool):
    wide, small = pool
    robot = FakeRobot(initial=wide.mean[0]).override("g", SMALL_OBJECT, start=SMALL_FROM)
    node = SolutionPool("pool", solutions=pool, robot=robot)
    result = tick_until_done(node, step=robot.step)
    assert result.status == Status.SUCCESS, node.feedback_message
    (switch,) = node.transitions
    assert (switch.from_solution, switch.to_solution, switch.modality) == (0, 1, "gripper")
    assert switch.from_step >= SMALL_FROM + 29
    assert phase_of(small, switch.to_step) == "holding"
    assert robot.holds == []  # a switch moves on, it does not hold


def test_pool_fails_without_an_alternative(pool):
    wide, _ = pool
    robot = FakeRobot(initial=wide.mean[0]).deviate("fz", -30.0, start=50)
    node = SolutionPool("pool", solutions=[wide], robot=robot)
    result = tick_until_done(node, step=robot.step)
    assert result.status == Status.FAILURE
    assert "no other solution" in node.reason and robot.holds


def test_pool_fault_holds_and_fails(pool):
    robot = FakeRobot(initial=pool[0].mean[0]).fail(at=5, error=OSError("bus"))
    node = SolutionPool("pool", solutions=pool, robot=robot)
    assert tick_until_done(node, step=robot.step).status == Status.FAILURE
    assert node.fault is not None and "OSError: bus" in node.fault.reason
    assert robot.holds == [5]


def test_the_approach_moves_the_hand_and_leaves_the_gripper_as_it_was(pool):
    wide, small = pool
    robot = FakeRobot(initial=wide.mean[0]).override("g", SMALL_OBJECT, start=SMALL_FROM)
    node = SolutionPool("pool", solutions=pool, robot=robot)
    ticks = 0
    while node.status != Status.FAILURE and not node.transitions:
        node.tick_once()
        robot.step()
        ticks += 1
    (switch,) = node.transitions
    approach = robot.commands[-1]
    entry = small.mean[switch.to_step]
    assert approach[:7] == pytest.approx(entry[:7])  # the pose of the entry state
    before = robot.commands[-2]
    assert approach[13:] == pytest.approx(before[13:])  # the gripper as commanded before
    assert set(switch.distances) == {"pose", "wrench", "gripper"}
    assert switch.distance == pytest.approx(
        entry_point(pool, np.array(switch.measured), exclude=[0]).distance
    )


def test_a_visited_solution_stays_a_candidate_unless_excluded(pool):
    wide, _ = pool

    def run(**options):
        robot = FakeRobot(initial=wide.mean[0]).deviate("fz", -30.0, start=50)
        node = SolutionPool("pool", solutions=pool, robot=robot, **options)
        tick_until_done(node, step=robot.step)
        return node

    faithful = run()  # back to solution 0 after solution 1, until the switches run out
    assert [t.to_solution for t in faithful.transitions] == [1, 0]
    assert "after 2 switches" in faithful.reason
    excluding = run(exclude_visited=True)
    assert [t.to_solution for t in excluding.transitions] == [1]
    assert "no other solution" in excluding.reason


def _blocked(pool, **options):
    """A switch to the small solution whose entry the hand never reaches (held 5 cm off);
    the pool, and the ticks from the switch to the end."""
    wide, small = pool
    robot = FakeRobot(initial=wide.mean[0]).override("g", SMALL_OBJECT, start=SMALL_FROM)
    node = SolutionPool("pool", solutions=pool, robot=robot, **options)
    while not node.transitions and node.status != Status.FAILURE:
        node.tick_once()
        robot.step()
    switched = robot.t
    robot.deviate("z", 0.05, start=switched)
    tick_until_done(node, step=robot.step)
    return node, robot.t - switched


def test_a_switch_that_does_not_arrive_fails_after_the_entered_solutions_duration(pool):
    node, ticks = _blocked(pool)
    assert node.status == Status.FAILURE
    assert node.reason == "the entry state of the alternative solution was not reached"
    assert node.arrivals == [None]
    assert ticks == node.solutions[1].n_steps  # the default: the entered solution's duration
    short, ticks = _blocked(pool, arrival_ticks=20)
    assert short.status == Status.FAILURE and short.arrivals == [None] and ticks == 20
    with pytest.raises(ValueError, match="arrival_ticks must be >= 1"):
        robot = FakeRobot(initial=pool[0].mean[0])
        SolutionPool("pool", solutions=pool, robot=robot, arrival_ticks=0)


def test_a_switch_that_arrives_records_how_long_it_took(pool):
    wide, small = pool
    robot = FakeRobot(initial=wide.mean[0]).override("g", SMALL_OBJECT, start=SMALL_FROM)
    node = SolutionPool("pool", solutions=pool, robot=robot)
    tick_until_done(node, step=robot.step)
    assert len(node.arrivals) == len(node.transitions) >= 1
    assert all(a is not None and a >= 1 for a in node.arrivals)
