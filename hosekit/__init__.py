"""hosekit: a replication suite for J. M. López Guede, *Reinforcement learning for linked
multicomponent robotic systems*, PhD thesis, Universidad del País Vasco / Euskal Herriko
Unibertsitatea, 2012 (supervised by M. Graña Romay).

Layers, bottom to top (:data:`LAYERS`; each module imports only from its own layer and the
layers below, a chapter from no other chapter; ``tests/test_layers.py`` reads every import):

- utilities: :mod:`hosekit.validate` (argument checks), :mod:`hosekit.stats` (intervals),
  :mod:`hosekit.linalg` (small dense algebra in a fixed order);
- geometry: :mod:`hosekit.bspline` (cubic B-splines), :mod:`hosekit.geometry` (polylines);
- physics: :mod:`hosekit.hose_model` (the hose interface), :mod:`hosekit.geds` (the GEDS
  hose), :mod:`hosekit.chain` (the simple hose of chapter 6), :mod:`hosekit.spring` (the spring
  chain);
- control: :mod:`hosekit.control` (the path H(s), the consensus estimator, the PI laws);
- task: :mod:`hosekit.deploy` (the hose-deployment task and its Gymnasium environments);
- learning: :mod:`hosekit.agents` (Q-learning, Dyna-Q, TRQ-learning);
- infrastructure: :mod:`hosekit.sweeps` and :mod:`hosekit.checkpoint` (jobs, seeds, cache),
  :mod:`hosekit.report` and :mod:`hosekit.plotting` (tables, figures, replication rows),
  :mod:`hosekit.costs` (what a run costs, ``--estimate``), :mod:`hosekit.warmup` (compiling the
  kernels once), :mod:`hosekit.run` (the papermill runner behind ``make figures``); they reach
  a chapter only through the function names its notebooks' metadata declares;
- experiment: :mod:`hosekit.experiment` (what the learning chapters share: run settings,
  greedy testing, summaries over seeds, the task's ceilings (the planner, the tabular
  estimate), the pricing of runs);
- chapters: :mod:`hosekit.ch2` ... :mod:`hosekit.ch6`, one package per chapter's notebooks,
  side by side;
- interactive: :mod:`hosekit.interactive` (the notebooks' widgets: the hose playground, the
  chapter 3 explorer, the policy replay), above the chapters it draws on, as the notebooks are.

:data:`LAYER_EXCEPTIONS` would list an import that crosses these lines; it is empty.
"""

from pathlib import Path as _Path

__version__ = "0.1.0"

LAYERS = (
    ("utilities", ("validate", "stats", "linalg")),
    ("geometry", ("bspline", "geometry")),
    ("physics", ("hose_model", "geds", "chain", "spring")),
    ("control", ("control",)),
    ("task", ("deploy",)),
    ("learning", ("agents",)),
    ("infrastructure", ("sweeps", "checkpoint", "report", "plotting", "costs", "warmup", "run")),
    ("experiment", ("experiment",)),
    ("chapters", ("ch2", "ch3", "ch4", "ch5", "ch6")),
    ("interactive", ("interactive",)),
)
"""The library's layers, bottom to top, and the top-level modules or packages in each."""

LAYER_EXCEPTIONS: dict[tuple[str, str], str] = {}
"""Imports that cross the layers of :data:`LAYERS` (importer, imported), each with its reason;
none do."""

REPO_ROOT = _Path(__file__).resolve().parent.parent
"""The repository (the default home of ``figures/``, ``data/`` and ``build/``)."""

PROFILES = ("smoke", "quick", "full")
"""Run sizes shared by every notebook: ``smoke`` (seconds, for the tests), ``quick`` (the
default, whose outputs are committed: about an hour for every notebook on 2 cores) and ``full``
(the thesis's scale: separate resumable commands, hours to days)."""


def code_digest() -> str:
    """SHA-256 (16 hex digits) of every ``hosekit/**/*.py`` source: part of the sweep cache key,
    so a cached result never outlives the code that computed it."""
    global _CODE_DIGEST
    if _CODE_DIGEST is None:
        import hashlib

        digest = hashlib.sha256()
        package = _Path(__file__).resolve().parent
        for path in sorted(package.rglob("*.py")):
            digest.update(str(path.relative_to(package)).encode())
            digest.update(path.read_bytes())
        _CODE_DIGEST = digest.hexdigest()[:16]
    return _CODE_DIGEST


_CODE_DIGEST = None


def _numba_cache_per_code_version() -> None:
    """Point Numba's on-disk cache at a folder named by :func:`code_digest`.

    Numba invalidates a cached kernel when *its own* source file changes, not when a kernel it
    calls (in another file) does, so an edit to ``geometry.py`` could leave a stale compiled
    ``deploy/states.py`` kernel in use. One cache folder per version of the library's sources
    rules that out; the price is one recompilation after each change. ``NUMBA_CACHE_DIR`` set
    by the user wins. The folder is ``build/numba/<digest>`` in a checkout, else under the user
    cache directory (``$XDG_CACHE_HOME`` or ``~/.cache``) /hosekit."""
    import os
    import sys

    if "NUMBA_CACHE_DIR" in os.environ:
        return
    if (REPO_ROOT / "pyproject.toml").exists():
        base = REPO_ROOT / "build"
    else:
        base = _Path(os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache") / "hosekit"
    folder = str(base / "numba" / code_digest())
    os.environ["NUMBA_CACHE_DIR"] = folder
    if "numba" in sys.modules:  # imported before hosekit: tell its live configuration too
        sys.modules["numba"].config.CACHE_DIR = folder


_numba_cache_per_code_version()


def _announce_compilation() -> None:
    """Log one line when a call must compile kernels (an empty cache): see
    :func:`hosekit.warmup.announce_compilation`."""
    try:
        from hosekit.warmup import announce_compilation
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    announce_compilation()


_announce_compilation()


def check_profile(profile):
    """Return ``profile`` if it is one of :data:`PROFILES`, else raise ``ValueError``."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    return profile


def _register_environments():
    """Make ``gymnasium.make("hosekit/HoseDeploy-v0", ...)`` (one robot) and
    ``gymnasium.make("hosekit/HoseDeployTeam-v0", ...)`` (n robots) work after
    ``import hosekit``, and ``gymnasium.make_vec(id, num_envs,
    vectorization_mode="vector_entry_point")`` give their native vector environments
    (:mod:`hosekit.deploy.vector`)."""
    try:
        import gymnasium
    except ImportError:  # the physics and the agents work without Gymnasium
        return
    if "hosekit/HoseDeploy-v0" not in gymnasium.registry:
        gymnasium.register(id="hosekit/HoseDeploy-v0",
                           entry_point="hosekit.deploy.env:HoseDeployEnv",
                           vector_entry_point="hosekit.deploy.vector:HoseDeployVectorEnv")
    if "hosekit/HoseDeployTeam-v0" not in gymnasium.registry:
        gymnasium.register(id="hosekit/HoseDeployTeam-v0",
                           entry_point="hosekit.deploy.team:HoseTeamEnv",
                           vector_entry_point="hosekit.deploy.vector:HoseTeamVectorEnv")


_register_environments()
