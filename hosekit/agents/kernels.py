"""Numba kernels of the tabular agents (thesis chapter 4); wrapped by :mod:`hosekit.agents`.

All kernels work in place on preallocated arrays and trust their inputs (the public classes
validate once, at the boundary). Randomness arrives as a buffer of uniforms in [0, 1) drawn from
the agent's ``numpy.random.Generator`` plus a one-element cursor array: passing the Generator
itself into a kernel costs about 9 microseconds per call (measured, numba 0.68), far more than a
tabular update.

Model tables shared by Dyna-Q and TRQ-learning: ``next_state[s, a]`` (-1 while unknown),
``reward[s, a]`` and ``terminal[s, a]`` (1 if the transition ends the episode); TRQ's kernel
takes them as the tuple ``tables = (next_state, reward, terminal)`` and its learning rule as the
tuple ``rule = (policy, epsilon, tau, alpha, gamma)`` (:data:`EPSILON_GREEDY` or
:data:`SOFTMAX`, then the settings of :class:`hosekit.agents.AgentSettings`): plain tuples, not
named ones, which numba's dispatcher types in compiled code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EPSILON_GREEDY = 0
SOFTMAX = 1

# Why trq_cached_steps returned control to Python.
STOP_MISS = 0
STOP_TERMINAL = 1
STOP_STEP_LIMIT = 2
STOP_REFILL = 3


@njit(cache=True)
def greedy_action(q, s, u):
    """Index of a maximal ``q[s, :]``, ties broken uniformly by the uniform ``u``."""
    n_actions = q.shape[1]
    best = q[s, 0]
    arg = 0
    n_ties = 1
    for a in range(1, n_actions):
        value = q[s, a]
        if value > best:
            best = value
            arg = a
            n_ties = 1
        elif value == best:
            n_ties += 1
    if n_ties == 1:
        return arg
    pick = min(int(u * n_ties), n_ties - 1)
    for a in range(n_actions):
        if q[s, a] == best:
            if pick == 0:
                return a
            pick -= 1
    return n_actions - 1


@njit(cache=True)
def select_action(q, s, policy, epsilon, tau, uniforms, cursor):
    """ε-greedy or softmax (eq. 4.2) choice in state ``s``; consumes 2 or 1 uniforms."""
    n_actions = q.shape[1]
    i = cursor[0]
    if policy == EPSILON_GREEDY:
        explore = uniforms[i]
        u = uniforms[i + 1]
        cursor[0] = i + 2
        if explore < epsilon:
            return min(int(u * n_actions), n_actions - 1)
        return greedy_action(q, s, u)
    # eq. (4.2) pi(s, a) = exp(Q(s,a)/tau) / sum_a' exp(Q(s,a')/tau), shifted by max for overflow
    cursor[0] = i + 1
    top = q[s, 0]
    for a in range(1, n_actions):
        top = max(top, q[s, a])
    total = 0.0
    for a in range(n_actions):
        total += math.exp((q[s, a] - top) / tau)
    threshold = uniforms[i] * total
    running = 0.0
    for a in range(n_actions):
        running += math.exp((q[s, a] - top) / tau)
        if threshold < running:
            return a
    return n_actions - 1


@njit(cache=True)
def q_update(q, s, a, r, s_next, terminal, alpha, gamma):
    """eq. (4.3) Q(s,a) <- Q(s,a) + alpha [r + gamma max_a' Q(s',a') - Q(s,a)].

    A transition that ends the episode bootstraps nothing (terminal states have value 0).
    """
    target = r
    if not terminal:
        best = q[s_next, 0]
        for a_next in range(1, q.shape[1]):
            best = max(best, q[s_next, a_next])
        target += gamma * best
    q[s, a] += alpha * (target - q[s, a])


@njit(cache=True)
def record_transition(next_state, reward, terminal, seen_states, n_seen, taken, n_taken, s, a,
                      s_next, r, done):
    """Model(s, a) <- s', r (Algorithm 4.2) and the lists of observed states and actions."""
    if next_state[s, a] < 0:
        if n_taken[s] == 0:
            seen_states[n_seen[0]] = s
            n_seen[0] += 1
        taken[s, n_taken[s]] = a
        n_taken[s] += 1
    next_state[s, a] = s_next
    reward[s, a] = r
    terminal[s, a] = done


@njit(cache=True)
def planning_updates(q, next_state, reward, terminal, seen_states, n_seen, taken, n_taken,
                     n_updates, alpha, gamma, uniforms, cursor):
    """The inner loop of Algorithm 4.2, run ``n_updates`` times; consumes 2 uniforms each.

    s <- random previously observed state, a <- random action previously taken in s,
    s', r <- Model(s, a), then the update of eq. (4.3).
    """
    i = cursor[0]
    count = n_seen[0]
    for _ in range(n_updates):
        s = seen_states[min(int(uniforms[i] * count), count - 1)]
        k = n_taken[s]
        a = taken[s, min(int(uniforms[i + 1] * k), k - 1)]
        i += 2
        q_update(q, s, a, reward[s, a], next_state[s, a], terminal[s, a], alpha, gamma)
    cursor[0] = i


@njit(cache=True)
def trq_cached_steps(q, tables, s, steps, max_steps, rule, uniforms, cursor, totals, path):
    """Algorithm 4.3 while T(s, a) is known: eq. (4.4) served from the ``tables``, choosing by
    the learning ``rule``.

    Runs from state ``s`` after ``steps`` steps of the episode until an action whose transition
    is unknown (a cache miss), a terminal transition, ``max_steps`` or a near-empty uniform
    buffer. Adds the rewards to ``totals[0]`` and the cache hits to ``totals[1]``, and writes
    the action of step ``k`` of the episode to ``path[k]`` (replayed when no jump exists).

    Returns
    -------
    (state, action, steps, reason): ``action`` is the chosen but unexecuted action on a miss
    (-1 otherwise); ``reason`` is one of the ``STOP_*`` codes.

    Notes
    -----
    ``benchmarks/bench_agents.py`` (100 x 100 torus, every transition cached, ε = 0.2): about
    62 ns per update (16 M updates/s) on one core of the shared 2-core machine, against about
    4.4 µs for the same loop in plain Python over NumPy arrays (about 70x).
    """
    next_state, reward, terminal = tables
    policy, epsilon, tau, alpha, gamma = rule
    last = uniforms.shape[0] - 2
    while steps < max_steps:
        if cursor[0] > last:
            return s, -1, steps, STOP_REFILL
        a = select_action(q, s, policy, epsilon, tau, uniforms, cursor)
        s_next = next_state[s, a]
        if s_next < 0:
            return s, a, steps, STOP_MISS
        done = terminal[s, a]
        path[steps] = a
        # eq. (4.4) Q(s,a) <- Q(s,a) + alpha [R(s,a) + gamma max_a' Q(T(s,a),a') - Q(s,a)]
        q_update(q, s, a, reward[s, a], s_next, done, alpha, gamma)
        totals[0] += reward[s, a]
        totals[1] += 1.0
        steps += 1
        s = s_next
        if done:
            return s, -1, steps, STOP_TERMINAL
    return s, -1, steps, STOP_STEP_LIMIT


@njit(cache=True)
def greedy_policy(q, out):
    """First maximising action of every row of ``q`` into ``out``."""
    for s in range(q.shape[0]):
        best = q[s, 0]
        arg = 0
        for a in range(1, q.shape[1]):
            if q[s, a] > best:
                best = q[s, a]
                arg = a
        out[s] = arg


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel on tiny arrays."""
    q = np.zeros((2, 2))
    next_state = np.full((2, 2), -1, dtype=np.int64)
    reward = np.zeros((2, 2))
    terminal = np.zeros((2, 2), dtype=np.uint8)
    seen = np.zeros(2, dtype=np.int64)
    n_seen = np.zeros(1, dtype=np.int64)
    taken = np.zeros((2, 2), dtype=np.int64)
    n_taken = np.zeros(2, dtype=np.int64)
    uniforms = np.full(16, 0.5)
    cursor = np.zeros(1, dtype=np.int64)
    totals = np.zeros(2)
    select_action(q, 0, EPSILON_GREEDY, 0.1, 1.0, uniforms, cursor)
    select_action(q, 0, SOFTMAX, 0.1, 1.0, uniforms, cursor)
    record_transition(next_state, reward, terminal, seen, n_seen, taken, n_taken, 0, 0, 1, 1.0, 1)
    q_update(q, 0, 0, 1.0, 1, 1, 0.5, 0.9)
    cursor[0] = 0
    planning_updates(q, next_state, reward, terminal, seen, n_seen, taken, n_taken, 2, 0.5, 0.9,
                     uniforms, cursor)
    cursor[0] = 0
    trq_cached_steps(q, (next_state, reward, terminal), 0, 0, 3,
                     (EPSILON_GREEDY, 0.0, 1.0, 0.5, 0.9), uniforms, cursor, totals,
                     np.zeros(3, dtype=np.int64))
    greedy_policy(q, np.zeros(2, dtype=np.int64))
