"""The notebooks' widgets (:mod:`hosekit.interactive`) without a browser: a control's value is
set (which fires its observers, as a browser would), the real GEDS move, closed loop or greedy
episode runs, and the recomputed state is checked against the library's own functions; a batch
run shows a PNG and no widget."""

import numpy as np
import pandas as pd
import pytest

from hosekit import REPO_ROOT
from hosekit.ch3.experiments import (
    ControlParams,
    hose_effect,
    model_params,
    seed_streams,
    weak_robot_config,
)
from hosekit.ch5 import single, team
from hosekit.deploy.base import FORCE_LIMIT, STRAIN_CAP, STRAIN_REFUSED
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.settings import ACTION_STEPS, READINGS, TaskConfig, TeamConfig
from hosekit.deploy.team import HoseTeamEnv
from hosekit.experiment import protocol
from hosekit.geds import Hose
from hosekit.interactive import ConsensusExplorer, HosePlayground, PolicyReplay
from hosekit.interactive._display import Widget
from hosekit.interactive.replay import agent_file, load_or_train, replay_run
from hosekit.report import WIDGETS_ENV, show_widgets
from hosekit.sweeps import job_rng

PNG = b"\x89PNG"


@pytest.fixture(autouse=True)
def _batch(monkeypatch):
    monkeypatch.setenv(WIDGETS_ENV, "0")


# --- the hose playground ----------------------------------------------------------------------

def _step_verdict(playground, reading, state, action):
    """What the task's own ``step`` says of ``action`` from the hose state ``state``."""
    config = TaskConfig.for_reading(reading, robot_speed=0.5 / playground.duration,
                                    n_control=playground.n_control)
    env = HoseDeployEnv(config, hose_params=playground.params)
    env.load_snapshot({"hose": state, "robots": np.array(state["targets"][-2:]).reshape(1, 2),
                       "goal": np.zeros(2), "turn": 0})
    env.observe()
    before = env.robots.copy()
    _, _, _, _, info = env.step(action)
    return info["outcome"], info["reason"], np.array_equal(env.robots, before)


def test_moving_the_target_slider_moves_the_hose_tip_and_redraws():
    playground = HosePlayground()
    start = playground.hose.get_state()
    first = playground.live_png()
    redraws = playground.redraws
    playground.controls["x"].value = 0.7
    playground.controls["y"].value = 0.5
    assert np.allclose(playground.robot, [0.7, 0.5])
    tip = playground.hose.evaluate(np.array([playground.params.length]))[0]
    assert np.allclose(tip, [0.7, 0.5], atol=1e-6)
    assert len(playground.moves) == 2 and playground.redraws == redraws + 2
    assert playground.live_png() != first and bytes(playground.live_png()).startswith(PNG)
    # the force shown is the one the same two GEDS moves give on their own
    hose = Hose.straight(playground.params, playground.solver(),
                         robot_knots=[playground.params.length])
    hose.set_state(start)
    hose.move_robots([[0.7, 0.0]], 1.0, n_steps=hose.settle_steps(1.0))
    result = hose.move_robots([[0.7, 0.5]], 1.0, n_steps=hose.settle_steps(1.0))
    assert np.array_equal(hose.control_points, playground.hose.control_points)
    largest = np.sqrt(np.max(np.sum(result.robot_forces[:, 0] ** 2, axis=-1)))
    assert playground.largest_force == pytest.approx(largest)
    u, strain = playground.strain()
    assert strain.max() == pytest.approx(np.max(np.linalg.norm(
        hose.evaluate(u, 1), axis=1) - 1.0))
    assert "thesis" in playground.status.value and "physical" in playground.status.value


def test_the_picture_holds_the_robot_its_force_and_the_sliders_follow_it():
    """The documented example: a pull far outside the workspace still draws its arrow inside
    the axes; a longer hose widens the sliders and the axes, and the sliders stay at the
    robot (a later move of one slider does not move the robot along the other)."""
    playground = HosePlayground()
    playground.widget  # noqa: B018
    playground.move_to(1.0, 0.45)
    ax = playground._axes[0]
    arrow = playground._artists["force"]
    assert arrow.get_visible() and playground.largest_force > 10.0
    (x0, y0), (x1, y1) = arrow._posA_posB
    for x, y in ((x0, y0), (x1, y1)):
        assert ax.get_xlim()[0] < x < ax.get_xlim()[1] and ax.get_ylim()[0] < y < ax.get_ylim()[1]
    playground.controls["length"].value = 1.4
    assert np.allclose(playground.robot, [1.4, 0.0])
    assert playground.controls["x"].value == pytest.approx(1.4)
    assert playground.controls["x"].max >= 1.4 and ax.get_xlim()[1] > 1.4 + 0.3
    playground.controls["y"].value = 0.2
    assert np.allclose(playground.robot, [1.4, 0.2])  # x stayed where the robot was


@pytest.mark.parametrize("action", range(4))
def test_the_verdicts_are_the_tasks_own_step(action):
    """A one-cell move from the tip (1, 0) judged by the playground equals what the task's
    ``step`` makes of the same action, under each reading."""
    playground = HosePlayground()
    state = playground.hose.get_state()
    target = playground.robot + 0.5 * np.array(ACTION_STEPS[action])
    playground.move_to(*target)
    for reading in READINGS:
        outcome, reason, stayed = _step_verdict(playground, reading, state, action)
        verdict = playground.verdicts[reading]
        assert (verdict.outcome, verdict.reason, verdict.refused) == (outcome, reason, stayed)


@pytest.mark.parametrize("reading", list(READINGS))
@pytest.mark.parametrize("n_robots", [1, 2])
def test_try_move_judges_as_step_does_once_the_v_flags_are_clear(reading, n_robots):
    """``try_move`` to an action's target gives that action's step outcome, reason and robots
    (the playground's verdict on a target that is not a cell move)."""
    if n_robots == 1:
        env = HoseDeployEnv(TaskConfig.for_reading(reading))
    else:
        env = HoseTeamEnv(TeamConfig.for_reading(reading))
    compared = 0
    for seed in range(6):
        env.reset(seed=seed)
        start = env.snapshot()
        for action in range(4):
            env.load_snapshot(start)
            env.observe()
            robot = env.turn
            flags = env.variables["V"]
            if (flags[robot] if n_robots > 1 else flags) >> action & 1:
                continue
            targets = env.robots.copy()
            targets[robot] += env.config.cell_size * np.array(ACTION_STEPS[action])
            _, _, _, _, info = env.step(action)
            stepped = env.robots.copy()
            env.load_snapshot(start)
            env.observe()
            assert env.try_move(targets, robot) == (info["outcome"], info["reason"])
            assert np.array_equal(env.robots, stepped)
            compared += 1
    assert compared >= 8


def test_a_pull_is_refused_by_force_under_physical_and_executed_under_thesis():
    playground = HosePlayground()
    playground.move_to(1.0, 0.5)  # stretches a 1 m hose by 12 %
    assert playground.verdicts["physical"].reason == FORCE_LIMIT
    assert playground.verdicts["physical"].refused
    assert not playground.verdicts["thesis"].refused
    assert playground.largest_force > 10.0  # the physical reading's limit


def test_the_strain_cap_refuses_under_both_readings_in_their_own_ways():
    playground = HosePlayground()
    playground.controls["length"].value = 0.5  # a new straight hose of 0.5 m
    assert np.allclose(playground.robot, [0.5, 0.0]) and not playground.moves
    playground.controls["x"].value = 1.0  # 100 % beyond the rest length: refused
    assert playground.controls["x"].value == pytest.approx(0.5)  # back at the robot
    playground.move_to(1.0, 0.9)  # 106 % beyond the rest length
    thesis, physical = playground.verdicts["thesis"], playground.verdicts["physical"]
    assert thesis.refused and thesis.reason == STRAIN_REFUSED
    assert thesis.outcome == "inconclusive" and "episode goes on" in thesis.text
    assert physical.refused and physical.reason == STRAIN_CAP and physical.outcome == "failure"
    assert playground.error and np.allclose(playground.robot, [0.5, 0.0])  # GEDS refused it too


def test_stiffness_and_duration_run_the_last_move_again_and_undo_reset_go_back():
    playground = HosePlayground()
    playground.move_to(1.0, 0.5)
    stiff = playground.largest_force
    playground.controls["youngs_modulus"].value = 1.0e6
    assert playground.params.youngs_modulus == pytest.approx(1.0e6)
    assert len(playground.moves) == 1 and np.allclose(playground.robot, [1.0, 0.5])
    assert playground.largest_force < stiff  # a softer hose pulls back less
    playground.controls["duration"].value = 3.0
    assert playground.duration == 3.0 and len(playground.moves) == 1
    playground.controls["undo"].click()
    assert np.allclose(playground.robot, [1.0, 0.0]) and not playground.moves
    assert playground.controls["x"].value == pytest.approx(1.0)
    playground.move_to(0.8, 0.3)
    playground.controls["reset"].click()
    assert np.allclose(playground.robot, [1.0, 0.0]) and not playground.history


def test_playground_arguments_are_checked():
    with pytest.raises(ValueError, match="n_control"):
        HosePlayground(n_control=2)
    with pytest.raises(ValueError, match="duration"):
        HosePlayground(duration=0.0)
    playground = HosePlayground()
    with pytest.raises(ValueError, match="x must be"):
        playground.move_to("far", 0.0)
    with pytest.raises(ValueError, match="duration"):
        playground.set_duration(-1.0)
    with pytest.raises(ValueError, match="youngs_modulus"):
        playground.set_hose(youngs_modulus=-5.0)
    with pytest.raises(ValueError, match="stiffness"):
        playground.set_hose(stiffness=3.0)


# --- the chapter 3 explorer -------------------------------------------------------------------

def _library_e_pos(model, stiffness, weak_fmax, speed, experiment_robot=0, seed=0):
    params = model_params(model, ControlParams(speed=speed))
    config = weak_robot_config(experiment_robot, stiffness, weak_fmax, 5.0, params=params)
    effect = hose_effect(config, seed_streams(seed, 1))
    return 1e3 * effect.e_pos(False)[0], 1e3 * effect.e_pos(True)[0]


def test_explorer_sliders_rerun_the_closed_loop_of_chapter_3():
    explorer = ConsensusExplorer()
    explorer.widget  # noqa: B018 (the live widget)
    first = explorer.live_png()
    redraws = explorer.redraws
    explorer.controls["stiffness"].value = 80.0
    explorer.controls["weak_fmax"].value = 1.5
    explorer.controls["model"].value = "one_sided"
    explorer.controls["speed"].value = 0.3
    without, with_hose = _library_e_pos("one_sided", 80.0, 1.5, 0.3)
    assert np.array_equal(explorer.e_pos["without"], without)
    assert np.array_equal(explorer.e_pos["with"], with_hose)
    assert explorer.growth_percent == pytest.approx(
        100 * (with_hose.sum() - without.sum()) / without.sum())
    assert explorer.redraws == redraws + 4 and explorer.live_png() != first
    explorer.controls["experiment"].value = "B"
    without, with_hose = _library_e_pos("one_sided", 80.0, 1.5, 0.3, experiment_robot=2)
    assert np.array_equal(explorer.e_pos["with"], with_hose)
    explorer.controls["time"].value = 0.9  # redraws, no new run
    assert np.array_equal(explorer.e_pos["with"], with_hose)


def test_explorer_shows_the_thesis_numbers_of_the_tables():
    """The thesis's e_pos shown beside ours are those of data/table_3_1.csv and 3_2."""
    for experiment, name in (("A", "table_3_1"), ("B", "table_3_2")):
        explorer = ConsensusExplorer(experiment=experiment)
        table = pd.read_csv(REPO_ROOT / "data" / f"{name}.csv")
        rows = table[(table.model == "literal") & (table.measure == "e_pos_i (1e-3 m^2)")]
        for ks in (0, 40):
            printed = rows[rows.Ks == float(ks)].sort_values("i").thesis.to_numpy()
            assert np.allclose(explorer.thesis()["e_pos"][ks], printed)
        assert "thesis" in explorer.status.value


def test_explorer_arguments_are_checked():
    with pytest.raises(ValueError, match="model"):
        ConsensusExplorer(model="rope")
    explorer = ConsensusExplorer()
    with pytest.raises(ValueError, match="weak_fmax"):
        explorer.update(weak_fmax=-1.0)
    with pytest.raises(ValueError, match="stiffness"):
        explorer.update(stiffness=float("nan"))
    with pytest.raises(ValueError, match="settings must be among"):
        explorer.update(gain=3.0)


def _rendered_whole(widget) -> np.ndarray:
    """The pixels of the widget's current state with its still part rendered whole."""
    widget._background = None
    widget.render()
    return np.array(widget.fig.canvas.buffer_rgba())


def test_a_picture_rendered_in_parts_is_the_picture_rendered_whole(monkeypatch):
    """A change that moves an axes's limits renders that axes's region only (the rest of the
    still part is kept); the picture comes out pixel for pixel as a whole render of the same
    state: a new view of the formation, a new experiment (ticks and thesis bars), a longer
    hose, a large strain."""
    regions = []
    render_region = Widget._render_region
    monkeypatch.setattr(Widget, "_render_region",
                        lambda self, ax: (regions.append(ax), render_region(self, ax)))
    explorer = ConsensusExplorer()
    playground = HosePlayground()
    changes = [(explorer, lambda: explorer.show_time(0.9)),
               (explorer, lambda: explorer.update(experiment="B")),
               (explorer, lambda: explorer.update(speed=0.5)),
               (playground, lambda: playground.set_hose(length=1.4)),
               (playground, lambda: playground.move_to(1.9, 0.0))]
    for widget, change in changes:
        widget.render()
        regions.clear()
        change()
        widget.render()
        assert regions, "the change renders a region"
        assert np.array_equal(np.array(widget.fig.canvas.buffer_rgba()), _rendered_whole(widget))


# --- the policy replay ------------------------------------------------------------------------

def test_replay_trains_the_agent_of_the_single_robot_job():
    config = replay_run("single", "smoke", "thesis", "X1", "trq")
    assert config in single.table_5_3_configs(single.STUDY_SIZES["smoke"],
                                              single.DeployRun.for_reading("thesis"))
    replay = PolicyReplay(task="single", profile="smoke", seed=3)
    job = single.train_and_test(config, job_rng(3, config, 0))
    assert np.array_equal(replay.policy, job["policy"])


def test_replay_trains_the_agent_of_the_team_job():
    config = replay_run("team", "smoke", "physical", algorithm="q_learning", reward_code=220)
    replay = PolicyReplay(task="team", profile="smoke", reading="physical",
                          algorithm="q_learning", reward_code=220, seed=1)
    job = team.train_and_test(config, job_rng(1, config, 0))
    assert len(replay.index) >= job["states_visited"]
    assert replay.agent.counters.env_steps == job["env_steps"]


@pytest.mark.parametrize("task", ["single", "team"])
def test_stepping_follows_the_greedy_episode(task):
    replay = PolicyReplay(task=task, profile="smoke", configuration_seed=5)
    test_env = (HoseDeployEnv(replay.config.task, hose_params=replay.config.hose)
                if task == "single" else replay.env)
    q = replay.q_values
    assert np.array_equal(q, replay.agent.q[replay.observation])
    replay.widget  # noqa: B018 (builds the live widget, whose picture counts redraws)
    first = replay.redraws
    replay.controls["step"].click()
    assert replay.steps == 1 and replay.redraws == first + 1
    after_one = replay.task_env.robots.copy()
    replay.go_to(1000)
    outcome, steps = replay.outcome, replay.steps
    episode = protocol.greedy_episode(test_env, replay.policy, 5)
    assert np.array_equal(episode["robots"][1], after_one)
    assert (episode["outcome"], len(episode["actions"])) == (outcome, steps)
    assert replay.done and replay.controls["step"].disabled
    assert "episode over" in replay.controls["outcome"].value
    assert "terminal state" in replay.q_note() and "never updated" not in replay.q_note()
    replay.controls["play"].value = 0  # back to the start: replayed
    assert not replay.controls["step"].disabled
    assert replay.steps == 0 and not replay.actions
    replay.controls["configuration_seed"].value = 6
    assert replay.configuration_seed == 6 and replay.steps == 0


def test_a_live_replay_saves_its_agent_and_reads_it_back(tmp_path, monkeypatch):
    monkeypatch.setenv(WIDGETS_ENV, "1")
    replay = PolicyReplay(task="team", profile="smoke", agent_dir=tmp_path)
    path = agent_file(replay.config, 0, 0, tmp_path)
    assert path.exists() and path.with_suffix(".codes.npy").exists()
    agent, index, loaded = load_or_train(replay.config, 0, 0, tmp_path)
    assert loaded and np.array_equal(agent.q, replay.agent.q)
    assert [index.code(r) for r in range(len(index))] == \
        [replay.index.code(r) for r in range(len(index))]
    assert "trained and saved" in replay.message


def test_a_batch_replay_trains_at_the_smoke_size_and_saves_nothing(tmp_path):
    replay = PolicyReplay(task="single", profile="quick", agent_dir=tmp_path)
    assert replay.profile == "smoke"
    assert replay.config == replay_run("single", "smoke")
    assert not any(tmp_path.iterdir())


def test_replay_arguments_are_checked():
    with pytest.raises(ValueError, match="task"):
        PolicyReplay(task="three")
    with pytest.raises(ValueError, match="reward_code"):
        replay_run("single", "smoke", reward_code=210)
    with pytest.raises(ValueError, match="state_model"):
        replay_run("single", "smoke", state_model="X9")
    with pytest.raises(ValueError, match="configuration_seed"):
        PolicyReplay(profile="smoke", configuration_seed=-1)


# --- batch and live display -------------------------------------------------------------------

def test_show_widgets_reads_the_environment(monkeypatch):
    monkeypatch.delenv("JPY_SESSION_NAME", raising=False)
    monkeypatch.delenv("VSCODE_PID", raising=False)
    monkeypatch.delenv(WIDGETS_ENV)
    assert not show_widgets()
    monkeypatch.setenv("JPY_SESSION_NAME", "/notebooks/ch2_hose_model.ipynb")
    assert show_widgets()
    monkeypatch.setenv(WIDGETS_ENV, "0")
    assert not show_widgets()


def test_a_batch_run_shows_a_png_and_a_live_one_the_widget(monkeypatch):
    import ipywidgets
    from IPython import display as ipython_display

    shown = []
    monkeypatch.setattr(ipython_display, "display", lambda *objects: shown.extend(objects))
    playground = HosePlayground()
    playground._ipython_display_()
    assert isinstance(shown[0], ipython_display.Image) and shown[0].data.startswith(PNG)
    assert "controls" not in playground.__dict__  # no widget opened in a batch run
    shown.clear()
    monkeypatch.setenv(WIDGETS_ENV, "1")
    playground._ipython_display_()
    assert shown == [playground.widget] and isinstance(shown[0], ipywidgets.VBox)
