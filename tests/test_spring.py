"""The clamped spring chain of thesis §3.2.2 (eq. 3.2, 3.3) and the force bound of §3.4."""

import math

import numpy as np
import pytest

from hosekit.spring import SpringChain, clamp_forces, hose_forces, spring_tractions


def test_no_force_in_compression_or_at_nominal_length():
    positions = np.array([[0.0, 0.0], [0.15, 0.0], [0.35, 0.0], [0.35, 0.05]])
    # gaps 0.15 (compressed), 0.20 (exactly L), 0.05 (folded back): all slack
    assert np.all(spring_tractions(positions, spacing=0.2, stiffness=40.0) == 0.0)


def test_hooke_beyond_nominal_length_along_the_line():
    beta = math.radians(30.0)
    positions = np.array([[1.0, 2.0], [1.0 + 0.3 * math.cos(beta), 2.0 + 0.3 * math.sin(beta)]])
    traction = spring_tractions(positions, spacing=0.2, stiffness=40.0)[0]
    # eq. 3.2: Ks (d - L) (cos beta, sin beta) = 40 * 0.1 = 4 N at 30 degrees
    np.testing.assert_allclose(traction, [4.0 * math.cos(beta), 4.0 * math.sin(beta)],
                               rtol=1e-12)


def test_hose_forces_are_equal_and_opposite():
    positions = np.array([[0.0, 0.0], [0.25, 0.0], [0.25, 0.3]])
    net = hose_forces(positions, spacing=0.2, stiffness=100.0)
    np.testing.assert_allclose(net[0], [5.0, 0.0])   # pulled towards robot 1
    np.testing.assert_allclose(net[2], [0.0, -10.0])  # pulled towards robot 1
    np.testing.assert_allclose(net.sum(axis=0), 0.0, atol=1e-12)


def test_clamp_keeps_direction_and_bounds_the_norm():
    forces = np.array([[6.0, 8.0], [0.3, -0.4]])
    clamped = clamp_forces(forces, fmax=[5.0, 5.0])
    np.testing.assert_allclose(clamped[0], [3.0, 4.0])
    np.testing.assert_allclose(clamped[1], [0.3, -0.4])


def test_stretched_pair_contracts_and_conserves_momentum():
    chain = SpringChain([[0.0, 0.0], [0.3, 0.0]], spacing=0.2, stiffness=40.0, mass=1.0,
                        fmax=5.0)
    for _ in range(10):
        chain.step(np.zeros((2, 2)), dt=0.01)
    assert chain.positions[1, 0] - chain.positions[0, 0] < 0.3
    assert chain.velocities[0, 0] > 0 and chain.velocities[1, 0] < 0
    np.testing.assert_allclose(chain.velocities.sum(axis=0), 0.0, atol=1e-12)


def test_slack_chain_does_not_move():
    chain = SpringChain.straight(4, spacing=0.2, stiffness=40.0, mass=1.0, fmax=5.0)
    chain.positions[:, 0] *= 0.9  # every gap 0.18 m < L
    before = chain.positions.copy()
    chain.step(np.zeros((4, 2)), dt=0.05)
    np.testing.assert_array_equal(chain.positions, before)


@pytest.mark.parametrize("force_bound, expected", [("commanded", 5.0 + 4.0), ("net", 5.0)])
def test_force_bound_readings(force_bound, expected):
    # the rear robot pushes forward with 10 N (clamped to 5 N); the stretched hose adds 4 N
    chain = SpringChain([[0.0, 0.0], [0.3, 0.0]], spacing=0.2, stiffness=40.0, mass=1.0,
                        fmax=5.0, force_bound=force_bound)
    chain.step(np.array([[10.0, 0.0], [0.0, 0.0]]), dt=1e-3)
    np.testing.assert_allclose(chain.velocities[0, 0] / 1e-3, expected)


@pytest.mark.parametrize("kwargs, name", [
    ({"stiffness": -1.0}, "stiffness"),
    ({"spacing": 0.0}, "spacing"),
    ({"mass": -2.0}, "mass"),
    ({"fmax": 0.0}, "fmax"),
    ({"drag": -0.1}, "drag"),
    ({"force_bound": "total"}, "force_bound"),
])
def test_invalid_chain_arguments_are_refused(kwargs, name):
    args = {"positions": [[0, 0], [0.2, 0]], "spacing": 0.2, "stiffness": 40.0, "mass": 1.0,
            "fmax": 5.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        SpringChain(**args)


def test_invalid_traction_arguments_are_refused():
    with pytest.raises(ValueError, match="stiffness"):
        spring_tractions([[0, 0], [1, 0]], 0.2, -40.0)
    with pytest.raises(ValueError, match="positions"):
        spring_tractions([[0, 0, 0], [1, 0, 0]], 0.2, 40.0)
    with pytest.raises(ValueError, match="fmax"):
        clamp_forces([[1.0, 0.0]], fmax=-1.0)


# --- the hose laws on hand-built chains (hosekit.spring.HOSE_MODELS) ---------------------------

STRETCHED_PAIR = [[0.0, 0.0], [0.3, 0.0]]  # 0.1 m beyond L = 0.2 m: T_0 = 40 * 0.1 = 4 N along +x


def test_two_sided_hose_is_action_and_reaction():
    # eq. 3.3 as printed: whatever holds the front robot back tows the rear robot forward
    net = hose_forces(STRETCHED_PAIR, spacing=0.2, stiffness=40.0, hose_model="two_sided")
    np.testing.assert_allclose(net, [[4.0, 0.0], [-4.0, 0.0]])
    np.testing.assert_allclose(net.sum(axis=0), 0.0, atol=1e-12)


def test_one_sided_hose_holds_the_front_robot_back_and_never_tows():
    net = hose_forces(STRETCHED_PAIR, spacing=0.2, stiffness=40.0, hose_model="one_sided")
    np.testing.assert_allclose(net, [[0.0, 0.0], [-4.0, 0.0]])
    chain = SpringChain(STRETCHED_PAIR, spacing=0.2, stiffness=40.0, mass=1.0, fmax=5.0,
                        hose_model="one_sided")
    for _ in range(10):
        chain.step(np.zeros((2, 2)), dt=0.01)
    assert np.all(chain.positions[0] == 0.0) and np.all(chain.velocities[0] == 0.0)
    assert chain.velocities[1, 0] < 0.0  # momentum is not conserved: the hose is one-sided


def test_load_only_hose_loads_a_drive_and_never_helps_it():
    forward = np.array([[3.0, 0.0], [3.0, 0.0]])
    net = hose_forces(STRETCHED_PAIR, 0.2, 40.0, hose_model="load_only", drive=forward)
    # the rear robot would be towed along its drive: dropped; the front one is held back: kept
    np.testing.assert_allclose(net, [[0.0, 0.0], [-4.0, 0.0]])
    backward = -forward
    net = hose_forces(STRETCHED_PAIR, 0.2, 40.0, hose_model="load_only", drive=backward)
    np.testing.assert_allclose(net, [[4.0, 0.0], [0.0, 0.0]])
    # a drive across the hose is neither loaded nor helped; a drive at 45 degrees is loaded by
    # the hose's component against it
    across = np.array([[0.0, 1.0], [0.0, 1.0]])
    np.testing.assert_allclose(hose_forces(STRETCHED_PAIR, 0.2, 40.0, "load_only", across), 0.0)
    slanted = np.array([[0.0, 0.0], [1.0, 1.0]])
    net = hose_forces(STRETCHED_PAIR, 0.2, 40.0, "load_only", slanted)
    np.testing.assert_allclose(net[1], [-2.0, -2.0])


def test_net_bound_lets_the_drive_exceed_fmax():
    # the front robot commands 10 N forward (Fmax 5 N) against the hose's 4 N pull back
    commanded = np.array([[0.0, 0.0], [10.0, 0.0]])
    chain = SpringChain(STRETCHED_PAIR, 0.2, 40.0, mass=1.0, fmax=5.0, force_bound="net")
    drive = chain.step(commanded, dt=1e-3)
    np.testing.assert_allclose(drive[1], [9.0, 0.0])  # own drive 9 N > Fmax: only the sum is 5 N
    np.testing.assert_allclose(chain.hose[1], [-4.0, 0.0])
    literal = SpringChain(STRETCHED_PAIR, 0.2, 40.0, mass=1.0, fmax=5.0)
    np.testing.assert_allclose(literal.step(commanded, dt=1e-3)[1], [5.0, 0.0])
    np.testing.assert_allclose(literal.velocities[1, 0] / 1e-3, 5.0 - 4.0)


def test_invalid_hose_law_arguments_are_refused():
    with pytest.raises(ValueError, match="hose_model"):
        hose_forces(STRETCHED_PAIR, 0.2, 40.0, hose_model="rigid")
    with pytest.raises(ValueError, match="drive"):
        hose_forces(STRETCHED_PAIR, 0.2, 40.0, hose_model="load_only", drive=[[1.0, 0.0]])
    with pytest.raises(ValueError, match="hose_model"):
        SpringChain(STRETCHED_PAIR, 0.2, 40.0, mass=1.0, fmax=5.0, hose_model="elastic")
