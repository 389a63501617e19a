"""Checkpoints for long single computations: arrays saved every N steps, resumed after a stop.

A :class:`Checkpoint` owns one ``.npz`` file. Every save writes a temporary file in the same folder
and renames it over the old one (``os.replace`` is atomic on POSIX and Windows), so a run killed at
any moment leaves either the previous checkpoint or the new one, never a torn file. It can also
hold the state of a ``numpy.random.Generator``, so a resumed run draws exactly the numbers the
uninterrupted run would have drawn.

Example
-------
A training loop over episodes (``q`` a Q-table, ``rng`` the run's generator); the key is the
configuration's stable text, so a changed configuration never resumes an old file::

    checkpoint = Checkpoint(folder / "dyna_q.npz", every=500,
                            key=hosekit.sweeps.canonical(config))
    saved = checkpoint.load(rng)            # restores rng's state too
    start = 0 if saved is None else saved.step
    if saved is not None:
        q = saved.arrays["q"]
    for episode in range(start, n_episodes):
        ...                                 # one episode, updating q in place
        checkpoint.maybe_save(episode + 1, {"q": q}, rng)
    checkpoint.clear()                      # optional, once the final result is stored

In a sweep, write the job as ``fn(config, rng, checkpoint=None)``: :func:`hosekit.sweeps.run_sweep`
hands it a checkpoint keyed by the job and clears it when the job returns.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

_STEP, _KEY, _RNG = "__step__", "__key__", "__rng__"


@dataclass
class Saved:
    """What :meth:`Checkpoint.load` returns."""

    step: int
    """The step count given to the save (e.g. episodes completed)."""
    arrays: dict[str, np.ndarray]
    """The arrays saved, by name."""


class Checkpoint:
    """One ``.npz`` checkpoint file, saved every ``every`` steps, atomically.

    Parameters
    ----------
    path
        The file (``.npz`` is appended if missing); its folder is created on the first save.
    every
        :meth:`maybe_save` saves when ``step`` is a multiple of ``every``.
    key
        Optional text identifying the computation (e.g. a sweep job's key). A file saved under
        another key is refused by :meth:`load`, so a checkpoint is never resumed by a run with a
        different configuration.
    """

    def __init__(self, path, every: int = 1, key: str | None = None):
        if path is None or str(path).strip() == "":
            raise ValueError("path must be a non-empty file path")
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"every must be a positive integer, got {every!r}")
        if key is not None and not isinstance(key, str):
            raise ValueError(f"key must be a string or None, got {key!r}")
        path = Path(path)
        self.path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        self.every = every
        self.key = key

    def __repr__(self) -> str:
        return f"Checkpoint({str(self.path)!r}, every={self.every}, key={self.key!r})"

    @property
    def exists(self) -> bool:
        """True if a checkpoint file is present."""
        return self.path.exists()

    def due(self, step: int) -> bool:
        """True when ``step`` is a multiple of ``every``."""
        return step % self.every == 0

    def save(self, step: int, arrays: Mapping[str, np.ndarray],
             rng: np.random.Generator | None = None) -> Path:
        """Write ``arrays`` (and ``rng``'s state) as the checkpoint at ``step``; return the path."""
        if isinstance(step, bool) or not isinstance(step, int | np.integer) or step < 0:
            raise ValueError(f"step must be a non-negative integer, got {step!r}")
        for name in arrays:
            if not isinstance(name, str) or not name.isidentifier() or name.startswith("__"):
                raise ValueError(f"array names must be identifiers not starting with '__', "
                                 f"got {name!r}")
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator or None, got {rng!r}")
        payload = {name: np.asarray(value) for name, value in arrays.items()}
        payload[_STEP] = np.asarray(int(step))
        if self.key is not None:
            payload[_KEY] = np.asarray(self.key)
        if rng is not None:
            payload[_RNG] = np.asarray(json.dumps(rng.bit_generator.state))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.",
                                             suffix=".tmp")
        try:
            with os.fdopen(handle, "wb") as file:
                np.savez(file, **payload)
                file.flush()
                os.fsync(file.fileno())
            os.replace(temporary, self.path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        return self.path

    def maybe_save(self, step: int, arrays: Mapping[str, np.ndarray],
                   rng: np.random.Generator | None = None) -> bool:
        """:meth:`save` if :meth:`due` (``step``); return whether it saved."""
        if not self.due(step):
            return False
        self.save(step, arrays, rng)
        return True

    def load(self, rng: np.random.Generator | None = None) -> Saved | None:
        """The last checkpoint, or ``None`` if there is none; restores ``rng``'s state if given.

        Raises ``ValueError`` if the file was saved under another ``key``, or if ``rng`` is given
        and the file holds no generator state or one of another bit generator.
        """
        if not self.path.exists():
            return None
        with np.load(self.path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        stored_key = str(arrays.pop(_KEY)) if _KEY in arrays else None
        if stored_key != self.key:
            raise ValueError(f"{self.path} was saved under key {stored_key!r}, not {self.key!r}; "
                             f"delete it or use another path")
        step = int(arrays.pop(_STEP))
        state = arrays.pop(_RNG, None)
        if rng is not None:
            if state is None:
                raise ValueError(f"{self.path} holds no generator state to restore")
            state = json.loads(str(state))
            if state.get("bit_generator") != type(rng.bit_generator).__name__:
                raise ValueError(f"{self.path} holds a {state.get('bit_generator')} state, "
                                 f"rng uses {type(rng.bit_generator).__name__}")
            rng.bit_generator.state = state
        return Saved(step=step, arrays=arrays)

    def clear(self) -> None:
        """Delete the checkpoint file, if any."""
        self.path.unlink(missing_ok=True)
