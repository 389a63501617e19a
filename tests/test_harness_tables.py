"""The harness study's tables (hosekit.ch5.harness_tables): fit verdicts, the thesis's claims,
and a commentary rendered from data/ that follows the data."""

import numpy as np
import pandas as pd

from hosekit.ch5 import harness, harness_tables
from hosekit.experiment.harness import HARNESSES


def _runs(trq_success: float, q_success: float, trq_inconclusive=0.1, q_inconclusive=0.3):
    """Synthetic two-robot harness runs: 3 seeds of two cells, TRQ and Q-learning."""
    rows = []
    for cell, code in ((0.5, 210), (0.2, 210)):
        for algorithm, success, inconclusive in (("trq", trq_success, trq_inconclusive),
                                                 ("q_learning", q_success, q_inconclusive)):
            for seed in range(3):
                row = {"cell_size": cell, "reward_code": code, "algorithm": algorithm,
                       "n_episodes": 10, "replicate": seed, "task_reading": "as declared",
                       "tested_in_model": algorithm == "trq"}
                for name in HARNESSES:
                    s = success + 0.01 * seed
                    row.update({f"{name}_success": s, f"{name}_failure": 1 - s - inconclusive,
                                f"{name}_inconclusive": inconclusive, f"{name}_off_model": 0.0,
                                f"{name}_decisive_success": s / (1 - inconclusive),
                                f"{name}_simulator_steps": 5})
                row.update({c: 0.1 for c in harness.GAP_COLUMNS})
                rows.append(row)
    return pd.DataFrame(rows)


def test_claims_are_judged_by_the_sign_of_their_interval():
    claims = harness_tables.claims_table(_runs(0.8, 0.2))
    better = claims[claims.claim.str.startswith("TRQ-learning improves greatly")]
    assert set(better.verdict) == {"true"}
    assert np.allclose(better.ours, 0.6)
    fewer = claims[claims.claim.str.startswith("TRQ-learning ends fewer")]
    assert set(fewer.verdict) == {"true"}  # 0.1 against 0.3
    claims = harness_tables.claims_table(_runs(0.2, 0.8))
    assert set(claims[claims.claim.str.startswith("TRQ-learning improves")].verdict) == {"false"}
    denominator = claims[claims.thesis_lines == "5321-5323"]
    assert set(denominator.verdict) == {"true"}  # Q ahead and more inconclusive everywhere


def test_a_harness_fits_a_row_within_the_declared_tolerances():
    runs = _runs(0.88, 0.2)
    table = harness.harness_table(runs, ["cell_size", "reward_code", "algorithm"])
    verdict = harness_tables.team_verdicts(table)
    assert verdict.loc[0, "fits"] == "simulator, model, hybrid"  # 88-90 % within 5 points
    table.loc[table.harness == "model", "success"] = 0.5
    assert harness_tables.team_verdicts(table).loc[0, "fits"] == "simulator, hybrid"


def test_the_commentary_follows_the_data(tmp_path):
    runs = _runs(0.88, 0.2)
    table = harness.harness_table(runs, ["cell_size", "reward_code", "algorithm"])
    single = pd.DataFrame([{"state_model": m, "algorithm": a, "harness": h, "success": s,
                            "failure": 1 - s, "inconclusive": 0.0, "off_model": 0.0,
                            "decisive_success": s, "tested_in": h}
                           for m, a, s in (("X0", "q_learning", 0.73), ("X1", "trq", 0.79),
                                           ("X2", "trq", 0.5)) for h in HARNESSES])
    harness_tables.single_verdicts(single).to_csv(
        tmp_path / "ch5_harness_verdicts_single_thesis.csv", index=False)
    harness_tables.team_verdicts(table).to_csv(
        tmp_path / "ch5_harness_verdicts_team_thesis.csv", index=False)
    text = harness_tables.commentary(tmp_path, "thesis")
    assert "fits 2 of 3 Table 5.3 rows" in text and "50.0 %" in text
    single.loc[single.state_model == "X2", "success"] = 0.92
    single.loc[single.state_model == "X2", "failure"] = 0.08
    harness_tables.single_verdicts(single).to_csv(
        tmp_path / "ch5_harness_verdicts_single_thesis.csv", index=False)
    changed = harness_tables.commentary(tmp_path, "thesis")
    assert changed != text and "92.0 %" in changed
    assert "fits both chapters" in changed  # every row and Fig. 5.20 now fit
