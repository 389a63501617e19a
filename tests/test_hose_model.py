"""The hose interface of the task (:class:`hosekit.hose_model.HoseModel`): both hose models
satisfy it, and their shared state code round-trips."""

import numpy as np

from hosekit.chain import ChainHose
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv, TaskConfig
from hosekit.geds import Hose
from hosekit.hose_model import HoseModel


def test_both_hose_models_and_the_tasks_hoses_satisfy_the_interface():
    assert isinstance(Hose.straight(), HoseModel)
    assert isinstance(ChainHose.straight(), HoseModel)
    for env in (HoseDeployEnv(), HoseDeployEnv(TaskConfig(hose_model="simple")),
                HoseTeamEnv()):
        assert isinstance(env.hose, HoseModel)


def test_a_model_without_a_move_does_not_satisfy_it():
    class Drawing:
        control_points = targets = knots = np.zeros(2)
        time = 0.0

    assert not isinstance(Drawing(), HoseModel)


def test_state_round_trips_within_and_across_models():
    hose = Hose.straight()
    hose.drive(hose.robot_positions() + [[0.0, 0.1]], 0.5, 2)
    state = hose.get_state()
    other = Hose.straight()
    other.set_state(state)
    for key in ("control_points", "velocities", "targets"):
        assert np.array_equal(other.get_state()[key], state[key])
    assert other.time == hose.time > 0
    state["control_points"][0, 0] = 99.0  # a copy: the hose is untouched
    assert hose.control_points[0, 0] != 99.0
    chain = ChainHose.straight()  # the same layout (10 control points): the task's restore
    chain.set_state(hose.get_state())
    assert np.array_equal(chain.control_points, hose.control_points)
