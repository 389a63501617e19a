"""Chapter 3's models of the hose in the closed loop, the growth measures and the thesis's tables
checked against themselves."""

import numpy as np
import pytest

from hosekit.ch3.experiments import (
    MODELS,
    THESIS_TABLE_3_1,
    THESIS_TABLE_3_2,
    ControlParams,
    ExperimentConfig,
    GrowthRun,
    growth_configs,
    growth_job,
    growth_measures,
    hose_effect,
    model_params,
    run_experiment,
    seed_streams,
    thesis_consistency,
    weak_robot_config,
)
from hosekit.control import Path


def _effect(model, weak_robot, seeds=3):
    config = weak_robot_config(weak_robot, 40.0, params=model_params(model))
    return hose_effect(config, seed_streams(11, seeds))


def test_printed_model_tows_the_weak_rear_robot():
    # eq. 3.3's reaction force pulls the weak robot forward: its error falls with the hose
    effect = _effect("literal", 0)
    assert np.all(effect.e_pos(True)[:, 0] < 0.8 * effect.e_pos(False)[:, 0])
    assert np.all(effect.growth_percent < 0)


def test_one_sided_hose_leaves_the_rear_robot_alone_and_drags_the_others():
    effect = _effect("one_sided", 0)
    np.testing.assert_array_equal(effect.e_pos(True)[:, 0], effect.e_pos(False)[:, 0])
    increase = effect.e_pos(True)[:, 1:] - effect.e_pos(False)[:, 1:]
    assert np.all(increase.sum(axis=1) > 0)
    assert np.all(effect.growth_percent > 0)


def test_models_agree_without_hose():
    result = growth_job(GrowthRun(weak_robot=2, weak_fmax=2.5, healthy_fmax=5.0,
                                  stiffnesses=(0.0,), models=tuple(MODELS),
                                  params=ControlParams(), labels={}),
                        np.random.default_rng(5))
    for model in MODELS:
        np.testing.assert_array_equal(result["e_pos_with"][model][0], result["e_pos_without"])


def test_cruise_start_removes_the_start_up_transient():
    path = Path.straight(6.0, heading=0.4)
    errors = {}
    for start in ("rest", "cruise"):
        params = ControlParams(loss_probability=0.0, initial_spread=0.0, start=start)
        config = ExperimentConfig(stiffness=0.0, fmax=(5.0,) * 5, params=params, path=path)
        errors[start] = run_experiment(config, np.random.default_rng(0),
                                       record_every=10).trace.reference_error.max()
    assert errors["rest"] > 0.05
    assert errors["cruise"] < 2e-3  # what is left is the discrete step, not a transient


def test_growth_measures_by_hand():
    without = np.array([4.0, 1.0, 1.0, 1.0, 1.0])
    with_hose = np.array([4.0, 3.0, 2.0, 1.5, 1.5])
    measures = growth_measures(without, with_hose, weak_robot=0)
    assert measures["growth_percent"] == pytest.approx(100 * (12.0 / 8.0 - 1))
    assert measures["weak_change_percent"] == 0.0
    assert measures["healthy_increase"] == pytest.approx(4.0)
    assert measures["damped"] == 0.0  # the last two increases are equal, not falling
    with_hose[4] = 1.2
    assert growth_measures(without, with_hose, 0)["damped"] == 1.0
    # a weak robot in the middle: the increase must fall on both sides
    middle = growth_measures(np.ones(5), np.array([1.1, 1.5, 1.0, 1.6, 1.2]), weak_robot=2)
    assert middle["damped"] == 1.0
    assert growth_measures(np.ones(5), np.array([1.5, 1.1, 1.0, 1.6, 1.2]), 2)["damped"] == 0.0


def test_thesis_table_3_1_with_hose_violates_the_along_path_bound():
    table = thesis_consistency(THESIS_TABLE_3_1, "3.1")
    with_hose = table[table.Ks == 40]
    # e_dis printed 0.0 next to e_pos 10.0 and 6.9: the lags differ, so the pair must stretch
    assert not with_hose["within lower bound"].any()
    assert with_hose.iloc[0]["lower bound (errors along the path)"] == pytest.approx(
        (10.0 ** 0.5 - 6.9 ** 0.5) ** 2)
    assert table[table.Ks == 0]["within lower bound"].all()
    table_3_2 = thesis_consistency(THESIS_TABLE_3_2, "3.2")
    assert not table_3_2[table_3_2.pair == "1-2"]["within upper bound"].any()


def test_our_straight_path_run_respects_both_bounds():
    # on a straight path with perfect communication every error lies along the path and the
    # references keep the formation, so both bounds of thesis_consistency must hold
    params = model_params("one_sided", ControlParams(loss_probability=0.0, initial_spread=0.0))
    config = ExperimentConfig(stiffness=40.0, fmax=(2.5, 5.0, 5.0, 5.0, 5.0), params=params,
                              path=Path.straight(6.0, heading=-0.3))
    result = run_experiment(config, np.random.default_rng(0))
    root = np.sqrt(result.e_pos)
    low, high = (root[:-1] - root[1:]) ** 2, (root[:-1] + root[1:]) ** 2
    assert np.all(result.e_dis >= low * (1 - 1e-9))
    assert np.all(result.e_dis <= high * (1 + 1e-9))
    assert result.e_dis[0] > 0.5 * low[0] and low[0] > 0


@pytest.mark.parametrize("kwargs, name", [
    ({"models": ["literal", "spring"]}, "models"),
    ({"stiffnesses": [-1.0]}, "stiffnesses"),
    ({"experiments": ["C"]}, "experiments"),
    ({"weak_fmax": [0.0]}, "weak_fmax"),
    ({"mass_of_hose": [1.0]}, "axes"),
])
def test_invalid_growth_configs_are_refused(kwargs, name):
    args = {"models": ["literal"], "stiffnesses": [40.0]}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        growth_configs(**args)


def test_invalid_model_choices_are_refused():
    with pytest.raises(ValueError, match="model"):
        model_params("rigid")
    with pytest.raises(ValueError, match="hose_model"):
        ControlParams(hose_model="rigid")
    with pytest.raises(ValueError, match="start"):
        ControlParams(start="moving")


def test_closest_to_thesis_picks_the_smallest_gap():
    import pandas as pd

    from hosekit.ch3.experiments import closest_to_thesis

    rows = []
    for speed, growth_a, growth_b in ((0.2, 10.0, 20.0), (0.3, 90.0, 100.0), (0.4, 200.0, 50.0)):
        for experiment, growth in (("A", growth_a), ("B", growth_b)):
            rows.append({"experiment": experiment, "speed": speed, "model": "one_sided",
                         "growth_percent": growth, "weak_without": 0.01,
                         "healthy_without": 0.001})
    closest = closest_to_thesis(pd.DataFrame(rows), ["speed"])
    assert closest.loc[0, "speed"] == 0.3
    assert closest.loc[0, "gap (percentage points)"] == pytest.approx(5.0 + 3.3)
    assert closest.loc[0, "weak e_pos A without hose (1e-3 m^2)"] == pytest.approx(10.0)
    with pytest.raises(ValueError, match="A and B"):
        closest_to_thesis(pd.DataFrame(rows[::2]), ["speed"])


def test_heat_map_is_symmetric_about_zero_and_keeps_the_backend():
    import matplotlib
    import pandas as pd

    from hosekit.ch3 import plots

    backend = matplotlib.get_backend()
    frame = pd.DataFrame({"model": ["literal"] * 4, "Ks": [10.0, 10.0, 40.0, 40.0],
                          "weak_fmax": [1.0, 2.5, 1.0, 2.5],
                          "growth_percent": [-30.0, 5.0, 120.0, 12.0]})
    fig, axes = plots.plot_growth_map(frame, "Ks", "weak_fmax", "Ks (N/m)", "Fmax (N)", "t",
                                      marker=(40.0, 2.5), marker_label="thesis")
    norm = axes[0, 0].collections[0].norm
    assert (norm.vmin, norm.vmax) == (-120.0, 120.0)
    assert matplotlib.get_backend() == backend
    matplotlib.pyplot.close(fig)


def test_replication_rows_name_the_model_and_mark_the_opposite_sign():
    from hosekit.ch3.experiments import closest_model, effect_summary, replication_rows, run_models

    seeds = {name: np.random.SeedSequence(3).spawn(4) for name in ("A", "B")}
    effects = run_models(["literal", "one_sided"], seeds)
    summary = effect_summary(effects)
    assert set(summary["growth_percent (thesis)"]) == {95.0, 96.7}
    rows = replication_rows(summary, "smoke")
    assert len(rows) == 2 * 2 * 4
    growth = [r for r in rows if r["quantity"].startswith("e_pos growth")]
    literal = [r for r in growth if "as printed" in r["quantity"]]
    assert all("not replicated" in r["quantity"] and r["ours"] < 0 for r in literal)
    assert not any("not replicated" in r["quantity"] for r in growth if r not in literal)
    assert all(r["item"].startswith(("Table 3.1 (Exp. A", "Table 3.2 (Exp. B")) for r in rows)
    best, distance = closest_model(summary)
    assert best == "one_sided" and distance["literal"] > distance["one_sided"]
    with pytest.raises(ValueError, match="models"):
        run_models(["rigid"], seeds)
