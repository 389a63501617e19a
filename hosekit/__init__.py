"""hosekit: a replication suite for Linked Multi-Component Robotic Systems.

Layers (bottom to top): geometry (:mod:`hosekit.bspline`, :mod:`hosekit.geometry`), physics
(:mod:`hosekit.geds`), control, task, learning, experiments, reporting (:mod:`hosekit.report`)
and the notebook runner (:mod:`hosekit.run`).
"""

__version__ = "0.1.0"

PROFILES = ("smoke", "quick", "full")
"""Run sizes shared by every notebook: ``smoke`` (seconds, for the tests), ``quick`` (the
default: the whole suite in at most 15 minutes on 2 cores) and ``full`` (the thesis's scale)."""


def check_profile(profile):
    """Return ``profile`` if it is one of :data:`PROFILES`, else raise ``ValueError``."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    return profile


def _register_environments():
    """Make ``gymnasium.make("hosekit/HoseDeploy-v0", ...)`` work after ``import hosekit``."""
    try:
        import gymnasium
    except ImportError:  # the physics and the agents work without Gymnasium
        return
    if "hosekit/HoseDeploy-v0" not in gymnasium.registry:
        gymnasium.register(id="hosekit/HoseDeploy-v0",
                           entry_point="hosekit.deploy.env:HoseDeployEnv")


_register_environments()
