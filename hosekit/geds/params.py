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
FRICTION_LAWS = ("lagged", "implicit")
NEWTON_MATRICES = ("exact", "chord", "chord_move")
PREDICTORS = ("velocity", "scaled")
NEWTON_STOPS = ("update", "predicted")


@dataclass(frozen=True)
class SolverParams:
    """Numerical settings of the GEDS integrator."""

    n_control: int = 10
    """Number of B-spline control points n + 1 (thesis §2.3.6: 10)."""
    n_quad: int = 4
    """Gauss–Legendre points per knot span for the energy integrals (our choice)."""
    dt: float = 0.05
    """Time step, s (our choice: stable and accurate enough for 0.5 m/s robot moves)."""
    scheme: str = "backward_euler"
    """'backward_euler' (L-stable, dissipative: the default for the task) or 'midpoint'
    (implicit midpoint: symplectic, conserves energy without friction)."""
    newton_tol: float = 1e-8
    """Newton convergence tolerance on the control-point update, m."""
    max_newton: int = 25
    """Newton iterations allowed per step before the step is split in halves."""
    max_split: int = 4
    """A step that fails (Newton does not converge or the strain cap is exceeded) is retried
    split into 2, 4, ... ``2**max_split`` sub-steps before the move fails (our choice)."""
    linear_solver: str = "banded"
    """'banded' (banded Cholesky and Schur complement, the fast default) or 'dense' (plain dense
    LU of the whole KKT matrix, kept as the reference the benchmark compares against)."""
    max_strain: float = 0.2
    """Largest axial strain |eps_s| accepted before the state is declared invalid (a real hose
    breaks or buckles long before 20 %; our choice). Any positive number; ``math.inf`` turns the
    cap off (the hose stretches as the physics gives; compression is bounded by -1 anyway)."""
    friction: str = "lagged"
    """Ground friction in the implicit step (eq. 2.25): 'lagged' takes the regularised Coulomb
    coefficient at the step's start velocity (linear in the unknowns); 'implicit' takes the
    friction law at the step's own velocity (more accurate at large steps: the lagged law
    overstates the first step of a move from rest; our choice)."""
    newton_matrix: str = "exact"
    """Newton matrix of a move's steps: 'exact' (Hessian and factorisation at every iteration);
    'chord' reuses a step's factorisation over its iterations, 'chord_move' also across the
    steps of a move, refreshed whenever an update shrinks by less than ``chord_ratio`` (speed
    lever, needs the banded solver; our choice, opt-in: default 'exact')."""
    chord_ratio: float = 0.5
    """Largest ratio |dp_k| / |dp_(k-1)| of successive Newton updates a reused matrix may give
    before it is refreshed, dimensionless, in (0, 1) (our choice; only with a chord matrix)."""
    predictor: str = "velocity"
    """Newton's start in a move step: 'velocity' ``p + h v``; 'scaled' the previous step's
    displacement scaled by the robots' path increments (speed lever; our choice, opt-in:
    default 'velocity')."""
    newton_stop: str = "update"
    """When a move step's Newton ends: 'update' once an update is below ``newton_tol``;
    'predicted' one iteration earlier, once the contraction rate predicts the next one below it
    (saves the confirming Hessian and factorisation; speed lever, our choice, opt-in: default
    'update')."""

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
        if self.linear_solver not in ("banded", "dense"):
            raise ValueError(f"linear_solver must be 'banded' or 'dense', got "
                             f"{self.linear_solver!r}")
        validate.integer("max_split", self.max_split, 0, 20)
        if self.max_strain != math.inf:
            try:
                validate.number("max_strain", self.max_strain, 0.0, low_open=True)
            except ValueError:
                raise ValueError(f"max_strain must be a positive number, or math.inf for no "
                                 f"cap, got {self.max_strain!r}") from None
        validate.choice("friction", self.friction, FRICTION_LAWS)
        validate.choice("newton_matrix", self.newton_matrix, NEWTON_MATRICES)
        validate.number("chord_ratio", self.chord_ratio, 0.0, 1.0, low_open=True,
                        high_open=True)
        validate.choice("predictor", self.predictor, PREDICTORS)
        validate.choice("newton_stop", self.newton_stop, NEWTON_STOPS)
        if self.newton_matrix != "exact" and self.linear_solver != "banded":
            raise ValueError(f"newton_matrix={self.newton_matrix!r} reuses the banded "
                             f"factorisation: it needs linear_solver='banded', got "
                             f"{self.linear_solver!r}")

    def replace(self, **changes) -> SolverParams:
        """A copy with some fields changed (validated again)."""
        return SolverParams(**{**asdict(self), **changes})
