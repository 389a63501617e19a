"""One home for a job's seed streams (hosekit.sweeps.job_streams), and the committed
configurations keep their random streams."""

import hashlib

import numpy as np
import pytest

from hosekit.sweeps import job_seed, job_streams


def _state(sequence):
    return sequence.generate_state(4).tolist()


@pytest.mark.parametrize("seed", [0, 7, 2**40])
def test_a_root_seed_gives_the_children_of_its_seed_sequence(seed):
    streams = job_streams(seed, 3)
    expected = np.random.SeedSequence(seed).spawn(3)
    assert [_state(s) for s in streams] == [_state(s) for s in expected]
    assert [_state(s) for s in job_streams(seed, 5)[:3]] == [_state(s) for s in streams]


def test_a_generator_seeds_the_parent_with_four_draws():
    rng, twin = np.random.default_rng(11), np.random.default_rng(11)
    streams = job_streams(rng, 4)
    expected = np.random.SeedSequence(twin.integers(0, 2**63 - 1, size=4)).spawn(4)
    assert [_state(s) for s in streams] == [_state(s) for s in expected]
    assert rng.integers(1 << 30) == twin.integers(1 << 30)  # both advanced alike


@pytest.mark.parametrize("source, n, name", [(-1, 2, "source"), (1.5, 2, "source"),
                                              (True, 2, "source"), (0, 0, "n"), (0, 2.0, "n")])
def test_bad_arguments_are_named(source, n, name):
    with pytest.raises(ValueError, match=name):
        job_streams(source, n)


def test_chapter_3_sweeps_keep_their_streams():
    """Every sensitivity-sweep job of every profile keeps the seed of the current results epoch
    (the configurations as typed GrowthRun records)."""
    from hosekit.ch3 import experiments as ex

    digest = hashlib.sha256()
    count = 0
    for profile in ("smoke", "quick", "full"):
        sweeps = ex.sensitivity_sweeps(ex.profile_sizes(profile), list(ex.MODELS), 40.0,
                                       ex.ControlParams(), 2.5, 5.0)
        for configs, n_seeds in sweeps.values():
            for config in configs:
                for replicate in range(n_seeds):
                    digest.update(repr(job_seed(0, config, replicate).spawn_key).encode())
                    count += 1
    assert (count, digest.hexdigest()[:16]) == (3336, "1d030a1f5de560fd")


def test_chapter_2_noise_seeds_are_unchanged():
    from hosekit.ch2.experiments import proof_of_concept_setup

    assert proof_of_concept_setup("quick", 0).seeds == [1610069009, 673228719, 1093961225,
                                                        1538509758, 1216546553]
    assert proof_of_concept_setup("full", 3).seeds[:4] == [819382448, 1645421708, 1304316154,
                                                           118549108]
