"""Analytic reference solutions and the validation cases of the GEDS model (thesis §2.3).

Used by the tests and by the chapter 2 notebook (``data/ch2_validation.csv``), so both check the
same cases: axial stretch ``dL = F L / (E A)`` (eq. 2.6), the small-load cantilever
``delta = F L^3 / (3 E I)``, the large-deflection elastica (convergence in the number of control
points), and the steady force needed to drag a straight hose along its axis.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
from scipy.integrate import solve_bvp
from tqdm.auto import tqdm

from hosekit.bspline import gauss_points
from hosekit.geds.hose import Hose
from hosekit.geds.params import HoseParams, SolverParams
from hosekit.report import replication_row

CONVERGENCE_N_CONTROL = {"smoke": (5, 10), "quick": (5, 7, 10, 14, 20),
                         "full": (5, 7, 10, 14, 20, 28, 40)}
"""Control-point counts of the convergence study per profile (``notebooks/ch2_hose_model``);
our choice (the thesis uses 10)."""
PRESTRAIN_HOSES = {"smoke": 10, "quick": 100, "full": 1000}
"""Random hoses of the prestrain-by-selection table per profile; our choice."""


def axial_stretch(params: HoseParams, force: float, n_control: int = 10) -> dict:
    """Pull the tip of a clamped straight hose with ``force`` along its axis (static)."""
    hose = Hose.straight(params, SolverParams(n_control=n_control), source="clamped")
    hose.equilibrium(hose.point_load(params.length, [force, 0.0]))
    simulated = hose.arc_length() - params.length
    analytic = force * params.length / params.stretching_stiffness
    return {"case": "axial stretch dL = F L/(EA)", "n_control": n_control,
            "reference": analytic, "simulated": simulated,
            "rel_error": abs(simulated - analytic) / analytic}


def cantilever_tip(params: HoseParams, force: float, n_control: int = 10) -> dict:
    """Small transverse tip load on a clamped straight hose (static)."""
    hose = Hose.straight(params, SolverParams(n_control=n_control), source="clamped")
    hose.equilibrium(hose.point_load(params.length, [0.0, force]))
    simulated = hose.evaluate([params.length])[0, 1]
    analytic = force * params.length**3 / (3.0 * params.bending_stiffness)
    return {"case": "cantilever delta = F L^3/(3EI)", "n_control": n_control,
            "reference": analytic, "simulated": simulated,
            "rel_error": abs(simulated - analytic) / abs(analytic)}


def elastica_tip(load_parameter: float) -> tuple[float, float]:
    """Tip of an inextensible cantilever under a transverse dead tip load, exact elastica.

    ``load_parameter = F L^2 / (E I)``. Returns ``(x_tip / L, y_tip / L)``, from
    ``theta'' = -alpha cos(theta)``, ``theta(0) = 0``, ``theta'(1) = 0`` solved by collocation.
    """
    s = np.linspace(0.0, 1.0, 201)

    def rhs(_, y):
        return np.vstack([y[1], -load_parameter * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])])

    def bc(ya, yb):
        return np.array([ya[0], yb[1], ya[2], ya[3]])

    guess = np.vstack([0.5 * load_parameter * s * (2 - s), load_parameter * (1 - s), s,
                       0.25 * load_parameter * s**2])
    solution = solve_bvp(rhs, bc, s, guess, tol=1e-10, max_nodes=100000)
    if not solution.success:
        raise RuntimeError(f"elastica reference did not converge: {solution.message}")
    return float(solution.y[2, -1]), float(solution.y[3, -1])


def elastica_case(params: HoseParams, load_parameter: float, n_control: int) -> dict:
    """Large-deflection cantilever against :func:`elastica_tip` (tip deflection, relative)."""
    force = load_parameter * params.bending_stiffness / params.length**2
    hose = Hose.straight(params, SolverParams(n_control=n_control), source="clamped")
    steps = 10
    for k in range(1, steps + 1):  # load stepping keeps Newton in its basin
        hose.equilibrium(hose.point_load(params.length, [0.0, force * k / steps]))
    simulated = hose.evaluate([params.length])[0, 1] / params.length
    _, analytic = elastica_tip(load_parameter)
    return {"case": f"elastica FL^2/EI={load_parameter:g}: y_tip/L", "n_control": n_control,
            "reference": analytic, "simulated": simulated,
            "rel_error": abs(simulated - analytic) / abs(analytic)}


def uniform_load_vector(hose: Hose, load_per_length) -> np.ndarray:
    """Generalised forces of a uniform load per unit length (eq. 2.25 integrated)."""
    nodes, weights = gauss_points(hose.knots, 4)
    force = np.asarray(load_per_length, dtype=float)
    return sum(w * hose.point_load(u, force) for u, w in zip(nodes, weights, strict=True))


def drag_force(params: HoseParams, speed: float, duration: float = 2.0,
               n_control: int = 10, dt: float = 0.01) -> dict:
    """Pull a straight hose (free at the source end) along its axis at constant ``speed``.

    At steady state the robot's force balances the ground friction on the whole hose:
    ``F = mu L (mu_c g v / sqrt(v^2 + v_reg^2)) + c_v L v``.
    """
    solver = SolverParams(n_control=n_control, dt=dt)
    hose = Hose.straight(params, solver, robot_knots=[params.length], source="free")
    target = np.array([[params.length + speed * duration, 0.0]])
    result = hose.move_robots(target, duration, smooth=False)
    tail = result.times > 0.75 * duration
    simulated = float(result.robot_forces[tail, 0, 0].mean())
    v, vr = speed, params.friction_regularisation
    analytic = params.length * (params.linear_density * params.coulomb_friction * params.gravity
                                * v / np.sqrt(v * v + vr * vr) + params.viscous_friction * v)
    return {"case": "drag force F = friction on the hose", "n_control": n_control,
            "reference": analytic, "simulated": simulated,
            "rel_error": abs(simulated - analytic) / analytic}


def free_motion_energy(params: HoseParams, duration: float = 1.0, dt: float = 0.002,
                       n_control: int = 10, scheme: str = "midpoint") -> dict:
    """Release a bent hose (pinned at the source) with friction off; total energy drift."""
    frictionless = params.replace(coulomb_friction=0.0, viscous_friction=0.0)
    theta = np.linspace(0.0, 1.0, 200)
    arc = params.length * np.column_stack([np.sin(theta), 1.0 - np.cos(theta)])
    hose = Hose.from_centerline(arc, frictionless, SolverParams(n_control=n_control, dt=dt,
                                                                scheme=scheme))
    hose.velocities[:] = 0.2 * np.column_stack([np.zeros(hose.n_control),
                                                np.linspace(0, 1, hose.n_control)])
    start = hose.energies()["total"]
    totals = [start]
    for _ in range(10):
        hose.settle(duration / 10)
        totals.append(hose.energies()["total"])
    drift = max(abs(t - start) for t in totals) / start
    return {"case": f"energy drift, no friction ({scheme}, dt={dt:g} s)", "n_control": n_control,
            "reference": 0.0, "simulated": drift, "rel_error": drift}


def robot_work_balance(params: HoseParams, dt: float = 0.005, scheme: str = "midpoint",
                       n_control: int = 10) -> dict:
    """Energy balance with the robot forces of eq. 2.23/2.27: with friction off, the work the
    tip robot does on the hose, ``sum_k F_k . (r_{k+1} - r_k)``, equals the change of the
    hose's total energy (exactly as dt -> 0 for the midpoint scheme; backward Euler also
    dissipates, so its work exceeds the energy gained)."""
    from hosekit.bspline import basis_matrix
    from hosekit.ch2.scenarios import arc_centerline

    frictionless = params.replace(coulomb_friction=0.0, viscous_friction=0.0)
    hose = Hose.from_centerline(arc_centerline(params.length, 1.0), frictionless,
                                SolverParams(n_control=n_control, dt=dt, scheme=scheme),
                                robot_knots=[params.length])
    start = hose.energies()["total"]
    target = hose.robot_positions() + np.array([[-0.2, 0.1]])
    result = hose.move_robots(target, 1.0, record=True)
    tip = basis_matrix(hose.knots, [params.length])[0]
    path = np.einsum("i,kij->kj", tip, result.snapshots)
    work = float(np.sum(np.einsum("kj,kj->k", result.robot_forces[:, 0], np.diff(path, axis=0))))
    gained = hose.energies()["total"] - start
    return {"case": f"robot work = energy gained ({scheme}, dt={dt:g} s)",
            "n_control": n_control, "reference": work, "simulated": gained,
            "rel_error": abs(gained - work) / abs(work)}


def validation_table(params: HoseParams | None = None, n_values=(5, 7, 10, 14, 20),
                     progress: bool = False) -> pd.DataFrame:
    """Every validation case, at 10 control points and, for the convergence study, at each of
    ``n_values``: columns ``case, n_control, reference, simulated, rel_error, tolerance,
    passed``. ``reference`` is the analytic value (for the work balance, the robot's work);
    ``passed`` is empty where a row is a point of the convergence study rather than a check.
    """
    params = HoseParams() if params is None else params
    rows = [dict(axial_stretch(params, 5.0), tolerance=0.01),
            dict(cantilever_tip(params, 1e-3), tolerance=0.02),
            dict(drag_force(params, 0.5), tolerance=0.01),
            dict(free_motion_energy(params), tolerance=0.01),
            dict(robot_work_balance(params), tolerance=0.01)]
    for n in tqdm(n_values, desc="control points", disable=not progress):
        rows.append(dict(elastica_case(params, 2.0, n), tolerance=1e-3 if n >= 10 else np.nan))
        rows.append(dict(cantilever_tip(params, 1e-3, n), tolerance=0.02))
    table = pd.DataFrame(rows)
    table["passed"] = (table["rel_error"] <= table["tolerance"]).where(table["tolerance"].notna())
    return table


def prestrain_by_selection(centerlines, params: HoseParams | None = None,
                           n_control: int = 10) -> pd.DataFrame:
    """Largest axial strain of hoses laid through ``centerlines`` (each of the hose's length)
    by the thesis's uniform selection and by the Greville selection (see
    :meth:`Hose.from_centerline`): a hose laid on the floor should start unstretched."""
    params = HoseParams() if params is None else params
    solver = SolverParams(n_control=n_control)
    rows = []
    for k, centerline in enumerate(centerlines):
        for selection in ("uniform", "greville"):
            hose = Hose.from_centerline(centerline, params, solver, selection=selection)
            rows.append({"hose": k, "selection": selection,
                         "max_strain": hose.energies()["max_strain"]})
    return pd.DataFrame(rows)


def params_table(params: HoseParams) -> pd.DataFrame:
    """The hose's parameters, one row per field, then its stiffnesses and mass per length."""
    return pd.DataFrame([{"field": f.name, "value": getattr(params, f.name)}
                         for f in dataclasses.fields(params)]
                        + [{"field": "E A (N)", "value": params.stretching_stiffness},
                           {"field": "E I (N m^2)", "value": params.bending_stiffness},
                           {"field": "mu (kg/m)", "value": params.linear_density}])


def replication_rows(table: pd.DataFrame, profile: str) -> list[dict]:
    """Rows of ``data/replication.csv`` from :func:`validation_table`: the axial stretch of
    eq. 2.6 (the thesis states the law, no value)."""
    axial = table[table["case"].str.startswith("axial")]
    if axial.empty:
        raise ValueError("table must hold the axial stretch case of validation_table")
    return [replication_row("eq_2_6", "axial stretch at 5 N (mm), ours against our own formula",
                            "dL = F L / (E A) (eq. 2.6; no value given)",
                            axial.iloc[0]["simulated"] * 1e3, n_seeds=1, profile=profile)]
