"""Path, formation (eq. 3.1), consensus (eq. 3.5), PI laws and the chapter 3 experiment API."""

import math

import numpy as np
import pytest

from hosekit.ch3.experiments import (
    ControlParams,
    ExperimentConfig,
    hose_effect,
    run_experiment,
    seed_streams,
    weak_robot_config,
)
from hosekit.control import Path, simulate_consensus
from hosekit.control.controllers import cooperation_velocity, tracker_force
from hosekit.stats import mean_ci


def test_formation_on_a_straight_path_is_exactly_L_apart():
    path = Path.straight(5.0, heading=0.7)
    s = path.formation(0.3, spacing=0.2, n_robots=5)
    np.testing.assert_allclose(s, 0.3 + 0.2 * np.arange(5), atol=1e-12)
    gaps = np.linalg.norm(np.diff(path.point(s), axis=0), axis=1)
    np.testing.assert_allclose(gaps, 0.2, atol=1e-12)


def test_formation_on_the_curve_keeps_chords_L_and_moves_ahead():
    path = Path.s_curve()
    for start in (0.5, 1.3, 2.9, 4.2):
        s = path.formation(start, spacing=0.2, n_robots=5)
        gaps = np.linalg.norm(np.diff(path.point(s), axis=0), axis=1)
        np.testing.assert_allclose(gaps, 0.2, atol=1e-11)
        # on an arc the look-ahead lies beyond s + L (a chord is shorter than its arc)
        assert np.all(np.diff(s) >= 0.2 - 1e-12)
    inside_arc = path.formation(1.5, 0.2, 2)
    assert inside_arc[1] - inside_arc[0] == pytest.approx(2 * math.asin(0.1), abs=1e-10)


def test_path_is_parameterised_by_arc_length_and_continuous():
    path = Path.s_curve()
    s = np.linspace(-0.5, path.length + 0.5, 4001)
    steps = np.linalg.norm(np.diff(path.point(s), axis=0), axis=1)
    np.testing.assert_allclose(steps, s[1] - s[0], rtol=1e-4)
    np.testing.assert_allclose(path.point(path.length), [4.0, 2.5], atol=1e-12)


def test_consensus_converges_without_loss():
    initial = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    trace = simulate_consensus(initial, steps=500, dt=0.01, gain=5.0, loss_probability=0.0,
                               rng=np.random.default_rng(1), speed=0.1)
    assert trace.spread[-1] < 1e-9
    # symmetric weights keep the mean, which drifts at v (eq. 3.5)
    assert trace.estimates[-1].mean() == pytest.approx(1.0 + 0.1 * 5.0, abs=1e-9)
    assert np.all(trace.delivered == 20)


def test_consensus_converges_under_95_percent_loss():
    initial = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    trace = simulate_consensus(initial, steps=3000, dt=0.01, gain=20.0, loss_probability=0.95,
                               rng=np.random.default_rng(2))
    assert trace.spread[-1] < 1e-3 * trace.spread[0]
    assert trace.delivered.mean() == pytest.approx(0.05 * 20, rel=0.15)
    assert np.any(trace.delivered == 0)


def test_consensus_with_every_message_lost_never_agrees():
    initial = np.array([0.0, 1.0, 2.0])
    trace = simulate_consensus(initial, steps=200, dt=0.01, gain=10.0, loss_probability=1.0,
                               rng=np.random.default_rng(3))
    assert trace.spread[-1] == pytest.approx(2.0)


def test_consensus_with_delay_still_converges():
    trace = simulate_consensus([0.0, 1.0, 2.0, 3.0], steps=2000, dt=0.01, gain=5.0,
                               loss_probability=0.5, rng=np.random.default_rng(4),
                               delay_steps=5)
    assert trace.spread[-1] < 1e-4


def test_pi_laws():
    integral = np.zeros(1)
    u = cooperation_velocity(0.1, integral, speed=0.2, kp=2.0, ki=1.0, dt=0.5)
    assert u == pytest.approx(0.2 + 2.0 * 0.1 + 1.0 * 0.05)
    integral2 = np.zeros(2)
    force = tracker_force([1.0, 2.0], [0.5, 2.5], integral2, kp=10.0, ki=4.0, dt=0.1)
    np.testing.assert_allclose(force, [10 * 0.5 + 4 * 0.05, -10 * 0.5 - 4 * 0.05])


def test_pi_tracker_follows_a_straight_path_without_hose():
    params = ControlParams(loss_probability=0.0, initial_spread=0.0)
    config = ExperimentConfig(stiffness=0.0, fmax=(5.0,) * 5, params=params,
                              path=Path.straight(6.0, heading=0.4))
    result = run_experiment(config, np.random.default_rng(0), record_every=10)
    error = result.trace.reference_error
    # starting from rest behind references already moving at v costs a transient of about
    # 0.1 m; the integral action then removes the lag at constant speed
    assert error.max() < 0.15
    assert np.all(error[len(error) // 2:] < 5e-3)
    assert np.all(error[-1] < 5e-4)
    np.testing.assert_allclose(result.trace.distances[-1], 0.2, atol=1e-4)


def test_experiment_is_reproducible_from_the_generator():
    config = weak_robot_config(0, 40.0, duration=5.0)
    first = run_experiment(config, np.random.default_rng(7))
    second = run_experiment(config, np.random.default_rng(7))
    np.testing.assert_array_equal(first.e_pos, second.e_pos)
    other = run_experiment(config, np.random.default_rng(8))
    assert not np.array_equal(first.e_pos, other.e_pos)


def test_hose_effect_pairs_runs_on_the_same_draws():
    effect = hose_effect(weak_robot_config(0, 0.0, duration=3.0), seed_streams(0, 2))
    np.testing.assert_allclose(effect.growth_percent, 0.0, atol=1e-9)


def test_confidence_interval():
    mean, low, high = mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0
    assert low == pytest.approx(2.0 - 4.302653 / math.sqrt(3), rel=1e-5)
    assert high == pytest.approx(2.0 + 4.302653 / math.sqrt(3), rel=1e-5)


@pytest.mark.parametrize("kwargs, name", [
    ({"loss_probability": 1.5}, "loss_probability"),
    ({"loss_probability": -0.1}, "loss_probability"),
    ({"consensus_gain": 1000.0}, "consensus_gain"),
    ({"mass": 0.0}, "mass"),
    ({"delay_steps": -1}, "delay_steps"),
    ({"force_bound": "both"}, "force_bound"),
])
def test_invalid_params_are_refused(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ControlParams(**kwargs)


def test_invalid_configs_are_refused():
    with pytest.raises(ValueError, match="stiffness"):
        weak_robot_config(0, -40.0)
    with pytest.raises(ValueError, match="fmax"):
        ExperimentConfig(stiffness=40.0, fmax=(5.0, 5.0))
    with pytest.raises(ValueError, match="weak_robot"):
        weak_robot_config(5, 40.0)
    with pytest.raises(ValueError, match="spacing"):
        ExperimentConfig(stiffness=0.0, fmax=(5.0,) * 5, path=Path.s_curve(radius=0.1))
    with pytest.raises(ValueError, match="rng"):
        run_experiment(weak_robot_config(0, 40.0), rng=0)
    with pytest.raises(ValueError, match="loss_probability"):
        simulate_consensus([0.0, 1.0], 10, 0.01, 1.0, 2.0, np.random.default_rng())
    with pytest.raises(ValueError, match="spacing"):
        Path.straight(1.0).formation(0.0, -0.2, 3)
