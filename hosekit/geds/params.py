"""Physical and numerical parameters of the GEDS hose (thesis §2.3).

The thesis gives no hose material, size or friction; every default below is our choice of a
plausible small rubber hose about 1 m long, as fits the thesis's 2 x 2 m workspace (§5.1).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from hosekit import validate


@dataclass(frozen=True)
class HoseParams:
    """Material, geometry and ground-contact parameters of a planar hose (SI units)."""

    length: float = 1.0
    """Rest length L of the hose, m (our choice: fits the 2 x 2 m workspace of §5.1)."""
    outer_radius: float = 0.01
    """Outer radius of the cross-section, m (our choice: a 2 cm garden hose)."""
    inner_radius: float = 0.006
    """Inner radius (bore); 0 for a solid cable, m (our choice)."""
    density: float = 1200.0
    """Density of the wall material, kg/m^3 (our choice: rubber)."""
    youngs_modulus: float = 5.0e6
    """Young's modulus E, Pa, used for both stretching (Es = EA) and bending (Eb = EI) (eq. 2.9;
    our choice: soft rubber)."""
    coulomb_friction: float = 0.4
    """Coulomb coefficient of the hose sliding on the floor, dimensionless (our choice)."""
    viscous_friction: float = 0.5
    """Viscous ground drag per unit length, N s/m per m of hose (our choice)."""
    friction_regularisation: float = 0.01
    """Speed below which Coulomb friction is smoothed (regularised), m/s (our choice)."""
    gravity: float = 9.81
    """Gravitational acceleration pressing the hose on the floor, m/s^2."""

    def __post_init__(self):
        validate.number("length", self.length, 0.0, low_open=True)
        validate.number("outer_radius", self.outer_radius, 0.0, low_open=True)
        validate.number("inner_radius", self.inner_radius, 0.0, self.outer_radius, high_open=True)
        validate.number("density", self.density, 0.0, low_open=True)
        validate.number("youngs_modulus", self.youngs_modulus, 0.0, low_open=True)
        validate.number("coulomb_friction", self.coulomb_friction, 0.0)
        validate.number("viscous_friction", self.viscous_friction, 0.0)
        validate.number("friction_regularisation", self.friction_regularisation, 0.0, low_open=True)
        validate.number("gravity", self.gravity, 0.0)

    @property
    def area(self) -> float:
        """Cross-section area A, m^2."""
        return math.pi * (self.outer_radius**2 - self.inner_radius**2)

    @property
    def second_moment(self) -> float:
        """Second moment of area I of the annulus, m^4."""
        return math.pi * (self.outer_radius**4 - self.inner_radius**4) / 4.0

    @property
    def stretching_stiffness(self) -> float:
        """Es = E A, N (eq. 2.6–2.9)."""
        return self.youngs_modulus * self.area

    @property
    def bending_stiffness(self) -> float:
        """Eb = E I, N m^2 (eq. 2.9)."""
        return self.youngs_modulus * self.second_moment

    @property
    def linear_density(self) -> float:
        """Mass per unit length mu, kg/m (the J of eq. 2.15 for the translations)."""
        return self.density * self.area

    def replace(self, **changes) -> HoseParams:
        """A copy with some fields changed (validated again)."""
        return HoseParams(**{**asdict(self), **changes})


SCHEMES = ("backward_euler", "midpoint")
LINEAR_SOLVERS = ("banded", "dense")
FRICTION_LAWS = ("lagged", "implicit")
NEWTON_STOPS = ("update", "predicted")


@dataclass(frozen=True)
class SolverParams:
    """Numerical settings of the GEDS integrator; the defaults are those of the chapter-2
    results (the hose-deployment task's are :data:`TASK_SOLVER`)."""

    n_control: int = 10
    """Number of B-spline control points n + 1 (thesis §2.3.6: 10)."""
    n_quad: int = 4
    """Gauss–Legendre points per knot span of the energy integrals (eq. 2.11; our choice)."""
    dt: float = 0.05
    """Time step, s (our choice: stable and accurate for the 0.5 m/s robot moves of ch. 2)."""
    scheme: str = "backward_euler"
    """'backward_euler' (L-stable, dissipative) or 'midpoint' (symplectic, energy-conserving)."""
    newton_tol: float = 1e-8
    """Newton convergence tolerance on the control-point update, m."""
    max_newton: int = 25
    """Newton iterations allowed per step before the step is split in halves."""
    max_split: int = 4
    """A failing step is retried split into 2, 4, ... ``2**max_split`` sub-steps (our choice)."""
    linear_solver: str = "banded"
    """'banded' (banded Cholesky and Schur complement) or 'dense' (dense LU, the reference)."""
    max_strain: float = 0.2
    """Largest axial strain |eps_s| accepted, > 0 (our choice); ``math.inf`` for no cap."""
    friction: str = "lagged"
    """Ground friction (eq. 2.25) at the step's start velocity ('lagged') or own ('implicit')."""
    newton_stop: str = "update"
    """Stop Newton at an update below newton_tol ('update') or an iteration sooner ('predicted')."""

    def __post_init__(self):
        if int(self.n_control) != self.n_control or self.n_control < 4:
            raise ValueError(f"n_control must be an integer >= 4, got {self.n_control!r}")
        if int(self.n_quad) != self.n_quad or not 1 <= self.n_quad <= 10:
            raise ValueError(f"n_quad must be an integer in [1, 10], got {self.n_quad!r}")
        validate.number("dt", self.dt, 0.0, 1.0, low_open=True)
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        validate.number("newton_tol", self.newton_tol, 0.0, low_open=True)
        if int(self.max_newton) != self.max_newton or self.max_newton < 1:
            raise ValueError(f"max_newton must be a positive integer, got {self.max_newton!r}")
        validate.choice("linear_solver", self.linear_solver, LINEAR_SOLVERS)
        validate.integer("max_split", self.max_split, 0, 20)
        if self.max_strain != math.inf:
            try:
                validate.number("max_strain", self.max_strain, 0.0, low_open=True)
            except ValueError:
                raise ValueError(f"max_strain must be a positive number, or math.inf for no "
                                 f"cap, got {self.max_strain!r}") from None
        validate.choice("friction", self.friction, FRICTION_LAWS)
        validate.choice("newton_stop", self.newton_stop, NEWTON_STOPS)

    def replace(self, **changes) -> SolverParams:
        """A copy with some fields changed (validated again)."""
        return SolverParams(**{**asdict(self), **changes})


TASK_SOLVER = {"dt": 0.5, "friction": "implicit", "newton_tol": 1e-4, "n_quad": 2,
               "newton_stop": "predicted"}
"""The GEDS solver fields of the hose-deployment task (chapter 5; the defaults of
:class:`hosekit.deploy.settings.TaskSettings`), our choices: two 0.5 s steps per 0.5 m action,
the implicit friction law (the lagged one overstates the first step of a move from rest, and with
it the robot's force), a Newton tolerance of 1e-4 m (shapes equal to those at 1e-8 m within
0.01 mm), 2 Gauss points per span (the shape error against a fine reference no larger than at 4)
and the predicted stop. ``benchmarks/bench_geds.py --levers`` measures this set against
SolverParams' own defaults at a 0.2 s step: 2.0x the speed per action, a median shape error of
10.4 mm against a dt = 0.002 s reference (11.3 mm) and 10 N force verdicts equal to the
reference's on 100 of 100 moves (93)."""
