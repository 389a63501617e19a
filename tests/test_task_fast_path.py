"""The task's inner loop without Python around the move: each shortcut gives
the same bits as the general code it replaces."""

import math

import numpy as np
import pytest

from hosekit.deploy import HoseDeployEnv, HoseTeamEnv
from hosekit.deploy.base import (
    _VERDICTS,
    GOAL,
    HOSE_OUT,
    SELF_CROSSING,
    _after_move,
    _largest_force,
)
from hosekit.deploy.initial import random_goal, random_polyline
from hosekit.deploy.states import encode
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geometry import segments_intersect_kernel


def _task_hose(**solver_fields):
    solver = SolverParams(n_control=10, dt=0.2, **solver_fields)
    return Hose.straight(HoseParams(), solver, robot_knots=[1.0])


def _state(hose):
    return (hose.control_points.copy(), hose.velocities.copy(), hose.targets.copy(), hose.time)


def _assert_same_state(a, b):
    for x, y in zip(a[:3], b[:3], strict=True):
        np.testing.assert_array_equal(x, y)
    assert a[3] == b[3]


@pytest.mark.parametrize("target", [[0.8, 0.4], [0.2, 0.4], [1.0, -0.5]])
def test_drive_is_move_robots_bit_for_bit(target):
    general, fast = _task_hose(), _task_hose()
    for hose in (general, fast):  # a second move starts from a moving, bent hose
        hose.move_robots([[0.9, 0.2]], 1.0, 5)
    move = general.move_robots([target], 1.0, 5)
    forces = fast.drive(np.array([target], dtype=float), 1.0, 5)
    _assert_same_state(_state(general), _state(fast))
    np.testing.assert_array_equal(forces, move.robot_forces)


def test_undo_drive_restores_the_state_before_the_move():
    hose = _task_hose()
    hose.move_robots([[0.9, 0.2]], 1.0, 5)
    before = _state(hose)
    hose.drive(np.array([[0.5, 0.5]]), 1.0, 5)
    assert not np.array_equal(hose.control_points, before[0])
    hose.undo_drive()
    _assert_same_state(_state(hose), before)


def test_undo_drive_without_a_drive_is_an_error():
    with pytest.raises(RuntimeError, match="successful drive"):
        _task_hose().undo_drive()


def test_a_refused_drive_raises_and_leaves_the_hose_as_it_was():
    """Pulling the tip 0.5 m beyond the hose's length passes the 20 % strain cap."""
    hose = _task_hose(max_strain=0.2)
    before = _state(hose)
    with pytest.raises(SimulationError) as refused:
        hose.drive(np.array([[1.5, 0.0]]), 1.0, 5)
    assert refused.value.kind == "strain_limit"
    _assert_same_state(_state(hose), before)


def test_largest_force_is_numpys():
    rng = np.random.default_rng(0)
    for shape in [(5, 1, 2), (3, 2, 2), (1, 3, 2)]:
        forces = rng.normal(scale=20.0, size=shape)
        assert _largest_force(forces) == np.sqrt(np.max(np.sum(forces**2, axis=-1)))


def _reference_random_polyline(rng, length, corners, max_turn_deg):
    """Algorithm 5.1's polyline as it was written in NumPy (the reference of the Python-float
    version, same draws)."""
    radius = length / corners
    max_turn = math.radians(max_turn_deg)
    for _ in range(10_000):
        points = [np.zeros(2)]
        heading = None
        for _ in range(10_000):
            if len(points) == corners + 1:
                break
            angle = rng.uniform(0.0, 2.0 * math.pi)
            candidate = points[-1] + radius * np.array([math.cos(angle), math.sin(angle)])
            if heading is not None:
                turn = (angle - heading + math.pi) % (2.0 * math.pi) - math.pi
                a = points[-1]
                crosses = any(segments_intersect_kernel(a[0], a[1], candidate[0], candidate[1],
                                                        p[0], p[1], q[0], q[1])
                              for p, q in zip(points[:-2], points[1:-1], strict=True))
                if abs(turn) > max_turn or crosses:
                    continue
            points.append(candidate)
            heading = angle
        if len(points) == corners + 1:
            return np.array(points)
    raise RuntimeError("no polyline")


@pytest.mark.parametrize("corners, max_turn", [(3, 60.0), (5, 90.0), (8, 150.0)])
def test_random_polyline_same_bits_and_draws_as_numpy(corners, max_turn):
    ours, theirs = np.random.default_rng(11), np.random.default_rng(11)
    for _ in range(50):
        got = random_polyline(ours, 1.0, corners, max_turn)
        np.testing.assert_array_equal(got, _reference_random_polyline(theirs, 1.0, corners,
                                                                      max_turn))
    assert ours.uniform() == theirs.uniform()  # the same number of draws


def test_after_move_verdicts_on_hand_built_hoses():
    straight = np.column_stack([np.linspace(0.0, 0.9, 10), np.zeros(10)])
    crossing = np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.3], [0.2, -0.2]])
    beyond = np.array([[0.0, 0.0], [0.5, 0.0], [1.2, 0.0]])
    goal_far, goal_near = np.array([-0.7, 0.7]), np.array([0.8, 0.1])

    def verdict(poly, goal, crossing_fails=True):
        return _VERDICTS[_after_move(poly, 1.0, crossing_fails, poly[-1], goal, 1.0, 0.5, 4)]

    assert verdict(straight, goal_far) == ("inconclusive", "")
    assert verdict(straight, goal_near) == ("goal", GOAL)  # tip (0.9, 0) and goal in one cell
    assert verdict(beyond, goal_near) == ("failure", HOSE_OUT)
    assert verdict(crossing, goal_far) == ("failure", SELF_CROSSING)
    assert verdict(crossing, goal_far, crossing_fails=False) == ("inconclusive", "")


def test_state_code_is_the_mixed_radix_encoding_of_the_variables():
    for model in ("X0", "Xc", "XP", "X1", "X2"):
        env = HoseDeployEnv(state_model=model)
        for seed in range(5):
            state, info = env.reset(seed=seed)
            values = [info["variables"][name] for name in env.config.variables]
            assert state == encode(values, env.config.radices)
            assert env.decode(state) == dict(zip(env.config.variables, values, strict=True))


def test_a_new_shape_gets_the_constraints_of_a_hose_built_in_it():
    """The constraint rows are built once per layout; a relaid hose has the targets and the
    clamp row of a hose constructed in that shape."""
    for source in ("pinned", "clamped"):
        solver = SolverParams(n_control=10)
        hose = Hose.straight(HoseParams(), solver, robot_knots=[1.0, 0.5], source=source)
        shape = np.column_stack([np.linspace(0.0, 0.9, 10), 0.1 * np.sin(np.arange(10))])
        shape[0] = 0.0
        hose.reset_shape(shape)
        fresh = Hose(shape, HoseParams(), solver, robot_knots=[1.0, 0.5], source=source)
        np.testing.assert_array_equal(hose.constraints, fresh.constraints)
        np.testing.assert_array_equal(hose.targets, fresh.targets)


def test_team_steps_use_each_actions_displacement():
    env = HoseTeamEnv(n_robots=2)
    env.reset(seed=3)
    before = env.robots.copy()
    robot, targets = env._targets(0)
    expected = before.copy()
    expected[robot] += env.config.cell_size * np.array(env.action_steps[0])
    np.testing.assert_array_equal(targets, expected)


def test_algorithm_5_1_draws_uniform_s_doubles_with_random():
    """``random_polyline`` and ``random_goal`` draw ``2 pi rng.random()`` and
    ``rng.random()`` where Algorithm 5.1 draws uniformly: the doubles of ``rng.uniform(0, 2 pi)``
    and ``rng.uniform()`` (NumPy draws ``low + (high - low) x``; with ``low`` 0 that is the
    product alone), so the configurations are those of the uniform calls."""
    two_pi = 2.0 * math.pi
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(20_000):
        assert two_pi * a.random() == b.uniform(0.0, two_pi)
        assert a.random() == b.uniform()
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    for _ in range(2_000):
        r = 1.0 * math.sqrt(b.uniform())
        angle = b.uniform(0.0, two_pi)
        np.testing.assert_array_equal(random_goal(a, 1.0),
                                      [r * math.cos(angle), r * math.sin(angle)])
