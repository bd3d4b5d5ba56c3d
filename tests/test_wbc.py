"""The whole-body QP on the real model: its answer obeys the physics it was given."""

from __future__ import annotations

import ast
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import osqp
import pinocchio as pin
import pytest

from walkctl.control.qp import INFEASIBLE, SOLVED, QPSettings, QPStatus
from walkctl.control.wbc.controller import WbcParams, WbcRequest, WholeBodyController
from walkctl.control.wbc.terms.contact_wrench import contact_wrench_matrix
from walkctl.robot.model import FOOT_LENGTH, FOOT_WIDTH, SIDES, RobotModel

TIGHT = WbcParams(qp=QPSettings(eps_abs=1e-10, eps_rel=1e-10, max_iter=20000, polish=True))
SUPPORTS = {"double": (True, True), "left": (True, False), "right": (False, True)}


def _state(model: RobotModel, seed: int, speed: float = 0.3):
    rng = np.random.default_rng(seed)
    q = model.standing_configuration()
    q[7:] += rng.normal(0.0, 0.05, len(q) - 7)
    v = rng.normal(0.0, speed, model.nv)
    return model.update(q, v)


def _request(support: str, rng: np.random.Generator) -> WbcRequest:
    contact = dict(zip(SIDES, SUPPORTS[support], strict=True))
    swing = {s: rng.normal(0.0, 1.0, 6) for s in SIDES if not contact[s]}
    return WbcRequest(contact, rng.normal(0.0, 0.5, 3), rng.normal(0.0, 0.5, 3), swing)


@pytest.mark.parametrize("support", list(SUPPORTS))
@pytest.mark.parametrize("seed", range(3))
def test_answer_satisfies_equations_of_motion_and_contact_limits(model: RobotModel, support: str, seed: int) -> None:
    # double support with the walking controller's stand-phase damping; two held feet move
    # slowly (decaying 0.3 rad/s on every joint at 40 /s takes more than the torque limits)
    state = _state(model, seed, speed=0.05 if support == "double" else 0.3)
    wbc = WholeBodyController(model, friction=0.8, params=TIGHT)
    request = _request(support, np.random.default_rng(seed))
    if support == "double":
        request = replace(request, contact_damping=40.0)
    result = wbc.solve(state, request)
    assert result.solved, result.status
    qdd, tau, lam = result.joint_accelerations, result.torques, result.wrench_sole_local
    # full Eq. 2: M qdd + h = S tau + sum_i J_i^T lambda_i (upper-body qdd = 0 by construction)
    rhs = np.concatenate([np.zeros(6), tau]) + sum(state.jacobian_sole_local[s].T @ lam[s] for s in SIDES)
    lhs = state.mass_matrix @ qdd + state.nonlinear_effects
    assert np.max(np.abs(lhs - rhs)) < 1e-6 * np.max(np.abs(state.nonlinear_effects))
    np.testing.assert_array_equal(qdd[model.upper_v_indices], 0.0)
    assert np.all(np.abs(tau) <= model.effort_limit + 1e-9)
    mu = 0.8 / np.sqrt(2)
    for side in SIDES:
        fx, fy, fz, tx, ty, tz = lam[side]
        if request.in_contact[side]:
            # a stance foot does not accelerate, but for the decay of the velocity the model sees
            acc = state.jacobian_sole_local[side] @ qdd + state.bias_sole_local[side]
            target = -request.contact_damping * state.velocity_sole_local[side]
            assert np.max(np.abs(acc - target)) < 1e-6
            assert fz >= -1e-6
            assert abs(fx) <= mu * fz + 1e-6 and abs(fy) <= mu * fz + 1e-6
            assert abs(tx) <= FOOT_WIDTH / 2 * fz + 1e-6 and abs(ty) <= FOOT_LENGTH / 2 * fz + 1e-6
        else:
            np.testing.assert_allclose(lam[side], 0.0, atol=1e-6)


def test_cop_is_inside_the_foot(model: RobotModel) -> None:
    state = _state(model, 5)
    wbc = WholeBodyController(model, friction=1.0, params=TIGHT)
    # a large sideways CoM acceleration in single support drives the CoP to the foot's edge
    result = wbc.solve(
        state,
        WbcRequest({"left": True, "right": False}, np.array([0.0, 3.0, 0.0]), np.zeros(3), {"right": np.zeros(6)}),
    )
    fx, fy, fz, tx, ty, tz = result.wrench_sole_local["left"]
    cop = np.array([-ty / fz, tx / fz])
    assert abs(cop[0]) <= FOOT_LENGTH / 2 + 1e-6 and abs(cop[1]) <= FOOT_WIDTH / 2 + 1e-6


def test_infeasible_request_gives_a_bounded_valid_answer(model: RobotModel) -> None:
    state = _state(model, 1)
    wbc = WholeBodyController(model, friction=1.0)
    for acc in (np.array([50.0, 0, 0]), np.array([0, 0, 50.0]), np.array([0, 0, -50.0]), np.full(3, 1e6)):
        result = wbc.solve(
            state, WbcRequest({"left": True, "right": False}, acc, np.full(3, 100.0), {"right": np.full(6, 1e3)})
        )
        assert np.all(np.isfinite(result.torques))
        assert np.all(np.abs(result.torques) <= model.effort_limit)


def test_fallback_on_solver_failure_is_the_last_good_torque_decayed(model: RobotModel) -> None:
    state = _state(model, 2)
    wbc = WholeBodyController(model, friction=1.0, params=replace(WbcParams(), backup_solver="none"))
    good = wbc.solve(state, _request("double", np.random.default_rng(0)))
    assert good.solved
    wbc.workspace.problem.update_settings(max_iter=1)
    relaxed = wbc.solve(_state(model, 3), _request("left", np.random.default_rng(1)))
    assert not relaxed.solved and np.any(relaxed.torques != good.torques * wbc.params.fallback_decay)  # re-solved
    wbc.relaxed_workspace.problem.update_settings(max_iter=1)
    failed = wbc.solve(_state(model, 6), _request("right", np.random.default_rng(4)))
    assert not failed.solved
    np.testing.assert_allclose(failed.torques, relaxed.torques * wbc.params.fallback_decay)


def test_free_range_resolve_keeps_the_stance_foot_exact(model: RobotModel) -> None:
    """With ``free_range_resolve`` a failed exact QP is re-solved with its joint-range rows
    dropped before the relaxed form: the stance foot's Eq. 3 still holds as an equality."""
    state = _state(model, 3)
    request = _request("left", np.random.default_rng(1))
    wbc = WholeBodyController(model, friction=1.0, params=replace(TIGHT, free_range_resolve=True, backup_solver="none"))
    wbc.solve(_state(model, 2), _request("double", np.random.default_rng(0)))  # sets up the workspaces
    wbc.workspace.problem.update_settings(max_iter=1)
    result = wbc.solve(state, request)
    assert not result.solved  # counted as a QP failure
    acc = state.jacobian_sole_local["left"] @ result.joint_accelerations + state.bias_sole_local["left"]
    assert np.max(np.abs(acc)) < 1e-6
    assert WholeBodyController(model, friction=1.0).free_range_workspace is None  # off by default


def test_cop_margin_keeps_the_cop_inside_the_sole_edges(model: RobotModel) -> None:
    margin = 0.02
    cone = contact_wrench_matrix(1.0, margin)
    np.testing.assert_array_equal(cone[:5], contact_wrench_matrix(1.0)[:5])  # friction rows unchanged
    assert np.any(cone @ np.array([0, 0, 100.0, 0, (FOOT_LENGTH / 2 - margin) * 100 + 0.1, 0]) < 0)
    assert np.all(cone @ np.array([0, 0, 100.0, 0, (FOOT_LENGTH / 2 - margin) * 100 - 0.1, 0]) >= 0)
    state = _state(model, 5)
    wbc = WholeBodyController(model, friction=1.0, params=replace(TIGHT, cop_margin=margin))
    result = wbc.solve(
        state,
        WbcRequest({"left": True, "right": False}, np.array([0.0, 3.0, 0.0]), np.zeros(3), {"right": np.zeros(6)}),
    )
    fx, fy, fz, tx, ty, tz = result.wrench_sole_local["left"]
    assert abs(tx / fz) <= FOOT_WIDTH / 2 - margin + 1e-6 and abs(ty / fz) <= FOOT_LENGTH / 2 - margin + 1e-6


def test_relaxed_resolve_obeys_the_floating_base_dynamics(model: RobotModel) -> None:
    """When the exact QP is infeasible the relaxed one still returns physics-consistent
    torques: the unactuated rows of Eq. 2 hold, wrenches stay in their cones."""
    state = _state(model, 4)
    wbc = WholeBodyController(model, friction=1.0, params=TIGHT)
    request = _request("left", np.random.default_rng(2))
    objective, constraint = wbc.build(state, request, relaxed=True)
    wbc.solve(state, request)  # sets up the workspaces
    x = wbc.relaxed_workspace.solve(objective.H, objective.c, constraint.G, constraint.lower, constraint.upper)
    assert x is not None
    assert np.all(constraint.G @ x >= constraint.lower - 1e-6) and np.all(constraint.G @ x <= constraint.upper + 1e-6)


def test_fixed_pattern_covers_every_state(model: RobotModel) -> None:
    wbc = WholeBodyController(model, friction=1.0)
    wbc.solve(_state(model, 0), _request("double", np.random.default_rng(0)))
    for seed in range(4):
        for support in SUPPORTS:
            objective, constraint = wbc.build(_state(model, 10 + seed), _request(support, np.random.default_rng(seed)))
            assert wbc.workspace.covers(objective.H, constraint.G)


def test_fast_assembly_matches_the_dense_build(model: RobotModel) -> None:
    """The per-tick path (Assembly.fill, into OSQP's value arrays) and the dense build sum the
    same terms: equal to rounding on perturbed states, every support, exact and relaxed."""
    wbc = WholeBodyController(model, friction=0.9)
    wbc.solve(_state(model, 0), _request("double", np.random.default_rng(0)))  # set-up runs the check once
    for seed in range(3):
        wbc.assembly.check(_state(model, 20 + seed), seed=seed)


class _KneeDamping:
    """A task added from outside the package: w ||qdd_knees + k v_knees||^2."""

    def __init__(self, model: RobotModel, weight: float) -> None:
        self.knees = [i for i, v in enumerate(model.leg_v_indices) if model.joint_names[v - 6].endswith("_kny")]
        self.model, self.weight = model, weight

    def write(self, state, request, relaxed, sink) -> None:
        jacobian = np.zeros((len(self.knees), self.model.nv))
        jacobian[np.arange(len(self.knees)), self.model.leg_v_indices[self.knees]] = 1.0
        sink.jacobian_rows(jacobian, -5.0 * state.v[self.model.leg_v_indices[self.knees]], self.weight)


def test_a_new_task_is_one_term_in_the_list(model: RobotModel) -> None:
    state, request = _state(model, 7), _request("left", np.random.default_rng(7))
    plain = WholeBodyController(model, friction=1.0).solve(state, request)
    wbc = WholeBodyController(model, friction=1.0)
    wbc.problem.tasks.append(_KneeDamping(model, 1e3))
    result = wbc.solve(state, request)  # the set-up check compares both paths with the new term
    assert result.solved and not np.array_equal(result.torques, plain.torques)


@pytest.fixture(scope="module")
def walking_ticks(model: RobotModel) -> dict[str, tuple]:
    """(state, request) the whole-body QP was given in a real closed-loop walk (walk.yaml at
    0.3 m/s): a tick of the weight shift (double support) and two of the first step."""
    from walkctl.config import load_experiment
    from walkctl.session import Session

    wanted = {"double support": 1000, "single support": 1560, "single support, late": 1700}
    captured: dict[int, tuple] = {}

    def capture(controller):
        solve, tick = controller.wbc.solve, [0]

        def recording(state, request):
            tick[0] += 1
            if tick[0] in wanted.values():
                captured[tick[0]] = (state, request)
            return solve(state, request)

        controller.wbc.solve = recording
        return controller

    exp = load_experiment(Path(__file__).resolve().parents[1] / "experiments" / "walk.yaml", ["duration=1.71"])
    with Session(exp, wrap_controller=capture) as session:
        session.run()
    return {name: (*captured[tick], exp.world.friction) for name, tick in wanted.items()}


@pytest.mark.parametrize("phase", ["double support", "single support", "single support, late"])
def test_daqp_gives_osqps_torques_on_a_walking_state(model: RobotModel, walking_ticks, phase: str) -> None:
    """``controller.wbc.solver: daqp``: DAQP solves the QP of a real walking tick, exact and
    relaxed, to the torques of a tight OSQP solve (and to within the default OSQP settings'
    accuracy of the default)."""
    state, request, friction = walking_ticks[phase]
    assert request.in_contact["left"] and (request.in_contact["right"] == (phase == "double support"))
    daqp = WholeBodyController(model, friction, WbcParams(solver="daqp"))
    tight = WholeBodyController(model, friction, TIGHT)
    default = WholeBodyController(model, friction)
    results = [wbc.solve(state, request) for wbc in (daqp, tight, default)]
    assert all(r.solved for r in results), [r.status for r in results]
    assert daqp.workspace.problem.__class__.__name__ == "DAQPProblem"
    np.testing.assert_allclose(results[0].torques, results[1].torques, atol=1e-4)  # [N m]
    np.testing.assert_allclose(results[0].torques, results[2].torques, atol=2.0)  # OSQP's eps 1e-5
    objective, constraint = daqp.build(state, request, relaxed=True)
    args = (objective.H, objective.c, constraint.G, constraint.lower, constraint.upper)
    relaxed = [wbc.torques_from_solution(state, wbc.relaxed_workspace.solve(*args)) for wbc in (daqp, tight)]
    np.testing.assert_allclose(*relaxed, atol=1e-4)


def test_statuses_are_osqps_own_by_name() -> None:
    assert QPStatus.SOLVED == osqp.SolverStatus.OSQP_SOLVED
    assert QPStatus.MAX_ITER_REACHED == osqp.SolverStatus.OSQP_MAX_ITER_REACHED
    assert set(SOLVED) == {QPStatus.SOLVED, QPStatus.SOLVED_INACCURATE}


def test_wbc_package_has_no_import_cycles() -> None:
    """Over every import in walkctl/control/wbc and walkctl/control/qp.py, module-level or inside
    functions."""
    root = Path(__file__).resolve().parents[1]
    files = [*sorted((root / "walkctl/control/wbc").rglob("*.py")), root / "walkctl/control/qp.py"]
    names = {".".join(f.relative_to(root).with_suffix("").parts).removesuffix(".__init__"): f for f in files}
    graph = {}
    for name, path in names.items():
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
            elif isinstance(node, ast.Import):
                imported |= {a.name for a in node.names}
        graph[name] = sorted(m for m in imported & names.keys() if m != name)

    def visit(name: str, path: tuple[str, ...]) -> None:
        for target in graph[name]:
            assert target not in path, f"import cycle: {' -> '.join((*path, target))}"
            visit(target, (*path, target))

    for name in graph:
        visit(name, (name,))


def test_wrench_cone_rows() -> None:
    cone = contact_wrench_matrix(1.0)
    assert np.all(cone @ np.array([0, 0, 100.0, 0, 0, 0]) >= 0)  # pure normal force: inside
    assert np.any(cone @ np.array([80.0, 0, 100.0, 0, 0, 0]) < 0)  # beyond mu/sqrt(2): outside
    assert np.any(cone @ np.array([0, 0, 100.0, 0, FOOT_LENGTH / 2 * 100 + 1, 0]) < 0)  # CoP beyond the toe


# --- Jacobians and J-dot v against finite differences -----------------------------------------------


def _along(model: RobotModel, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
    return pin.integrate(model.model, q, v * t)  # constant generalised velocity: qdd = 0


@pytest.mark.parametrize("seed", range(3))
def test_sole_jacobian_and_bias_against_finite_differences(model: RobotModel, seed: int) -> None:
    state = _state(model, seed)
    h = 1e-4
    for side in SIDES:
        fid = model.sole_frame_id[side]

        def pose(t: float, fid: int = fid) -> pin.SE3:
            pin.framesForwardKinematics(model.model, model.data, _along(model, state.q, state.v, t))
            return model.data.oMf[fid].copy()

        before, now, after = pose(-h), pose(0.0), pose(h)
        rotation = now.rotation
        velocity_world = (after.translation - before.translation) / (2 * h)
        omega_world = pin.log3(after.rotation @ before.rotation.T) / (2 * h)
        twist = state.jacobian_sole_local[side] @ state.v
        np.testing.assert_allclose(twist[:3], rotation.T @ velocity_world, atol=1e-6)
        np.testing.assert_allclose(twist[3:], rotation.T @ omega_world, atol=1e-6)
        acceleration_world = (after.translation - 2 * now.translation + before.translation) / h**2
        np.testing.assert_allclose(state.bias_sole_local[side][:3], rotation.T @ acceleration_world, atol=2e-4)
        h2 = 1e-3
        omega = [pin.log3(pose(t + h2 / 2).rotation @ pose(t - h2 / 2).rotation.T) / h2 for t in (-h2, h2)]
        np.testing.assert_allclose(
            state.bias_sole_local[side][3:], rotation.T @ (omega[1] - omega[0]) / (2 * h2), atol=2e-3
        )


@pytest.mark.parametrize("seed", range(3))
def test_com_jacobian_and_bias_against_finite_differences(model: RobotModel, seed: int) -> None:
    state = _state(model, seed)
    h = 1e-4
    com = [model.com(_along(model, state.q, state.v, t)) for t in (-h, 0.0, h)]
    np.testing.assert_allclose(state.jacobian_com @ state.v, (com[2] - com[0]) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(state.bias_com, (com[2] - 2 * com[1] + com[0]) / h**2, atol=2e-4)


def test_internal_wrench_form_prices_only_the_internal_directions(model: RobotModel) -> None:
    """On a real double-support state: the form is symmetric PSD of rank 6 (12 wrench
    coordinates - 6 of the net wrench), and zero exactly on the force distribution's own splits
    D^-1 G^T y, so adding such a split to any wrench leaves the penalty unchanged."""
    from walkctl.control.wbc.terms.internal_wrench import internal_wrench_hessian, wrench_to_com_map

    state = _state(model, 4, speed=0.05)
    com = state.position_com_in_world
    soles = state.transform_sole_to_world
    grasp = np.hstack([wrench_to_com_map(soles[s].rotation, soles[s].translation - com) for s in SIDES])
    diagonal = np.repeat([3e-6, 7e-6], 6)
    Q = internal_wrench_hessian(grasp, diagonal)
    np.testing.assert_allclose(Q, Q.T, atol=0.0)
    eigenvalues = np.linalg.eigvalsh(Q / diagonal.max())
    assert eigenvalues.min() > -1e-9
    assert int(np.sum(eigenvalues > 1e-6)) == 6
    rng = np.random.default_rng(0)
    split = (grasp / diagonal).T @ rng.normal(size=6)  # D^-1 G^T y
    assert np.max(np.abs(Q @ split)) < 1e-9 * np.max(np.abs(Q)) * np.max(np.abs(split))
    lam = rng.normal(size=12) * 100.0
    assert np.isclose((lam + split) @ Q @ (lam + split), lam @ Q @ lam, rtol=1e-9)
    # the map itself: a sole force at r from the CoM makes the moment r x f
    X = wrench_to_com_map(np.eye(3), np.array([0.1, 0.2, -1.0]))
    f = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(X @ np.r_[f, 0, 0, 0], np.r_[f, np.cross([0.1, 0.2, -1.0], f)])


@pytest.mark.parametrize("seed", [4, 5])
@pytest.mark.parametrize("internal_wrench", [1e-5, 1e-4])
def test_accurate_settings_reach_the_exact_torques_in_double_support(
    model: RobotModel, seed: int, internal_wrench: float
) -> None:
    """Issue #13: with eps 1e-5 and no internal-wrench penalty OSQP stops along the flat
    squeeze direction, more than 1 N m from the optimum on these two states (4.0 and 2.3 N m).
    With the default term (1e-5) or the stiffer 1e-4 of the accurate configuration, at eps
    1e-7 (docs/wbc.md), it lands within 1 N m of the same QP solved to 1e-10 with polishing."""
    state = _state(model, seed, speed=0.05)
    request = replace(_request("double", np.random.default_rng(seed)), contact_damping=40.0)
    defaults = WbcParams()

    def torques(weight: float, eps: float | None) -> np.ndarray:
        qp = TIGHT.qp if eps is None else replace(defaults.qp, eps_abs=eps, eps_rel=eps)
        params = replace(defaults, weights=replace(defaults.weights, internal_wrench=weight), qp=qp)
        result = WholeBodyController(model, friction=0.8, params=params).solve(state, request)
        assert result.solved
        return result.torques

    assert np.max(np.abs(torques(internal_wrench, 1e-7) - torques(internal_wrench, None))) < 1.0
    # the check can fail: without the term, at eps 1e-5, the same state is more than 1 N m off
    assert np.max(np.abs(torques(0.0, 1e-5) - torques(0.0, None))) > 1.0


def _torque_error_on_a_walk(wrench_unit: float) -> tuple[float, float]:
    """The largest |tau - tau_exact| [N m] over the ticks of 4.5 s of walking at 0.4 m/s (the
    walk's first touchdowns, then a 40 N lateral push from 4 s), in double and in single
    support: each tick's whole-body QP answered by the run's OSQP at the default eps 1e-5 and,
    on the same state and request, by DAQP (exact to ~1e-8 N m: docs/wbc.md, Solvers)."""
    from walkctl import Session, load_experiment

    exp = load_experiment(
        "push",
        [
            "duration=4.5",
            "perturbations.pushes=[{start: 4.0, duration: 0.5, force: [0.0, 40.0, 0.0], link: pelvis}]",
            f"controller.wbc.wrench_unit={wrench_unit}",
        ],
    )
    worst = {True: 0.0, False: 0.0}

    def compare(controller):
        wbc = controller.wbc
        exact = WholeBodyController(wbc.model, wbc.friction, replace(wbc.params, solver="daqp", wrench_unit=1.0))
        solve = wbc.solve

        def both(state, request):
            result = solve(state, request)
            reference = exact.solve(state, request)
            assert result.solved and reference.solved
            double = all(request.in_contact.values())
            worst[double] = max(worst[double], float(np.abs(result.torques - reference.torques).max()))
            return result

        wbc.solve = both
        return controller

    with Session(exp, wrap_controller=compare, metrics=False) as session:
        session.run()
        assert not session.fell
    return worst[True], worst[False]


def test_wrenches_in_kn_bring_osqp_within_1_nm_of_the_exact_torques() -> None:
    """Issue #13: OSQP at the project's eps 1e-5 stops short along the QP's nearly flat wrench
    directions (the feet's squeeze; a stance force through the CoM), tens of N m from the
    exact torques; with the wrenches in kN and kN m (``wrench_unit=1000``) it is within 1 N m
    on every tick of the same walk, in both supports."""
    double, single = _torque_error_on_a_walk(1000.0)
    assert double < 1.0 and single < 1.0
    # the check can fail: in N and N m the same walk is more than 1 N m off
    assert max(_torque_error_on_a_walk(1.0)) > 1.0


def _recorded_infeasible_states(model: RobotModel):
    """The noisy states (and requests) of noise.yaml, seed 3, whose exact QP was infeasible."""
    data = json.loads((Path(__file__).parent / "data" / "wbc_infeasible_states.json").read_text())
    for k in data["states"]:
        request = WbcRequest(
            k["in_contact"],
            np.array(k["acceleration_com_in_world"]),
            np.array(k["angular_acceleration_base_in_world"]),
            {side: np.array(a) for side, a in k["acceleration_sole_local"].items()},
            k["contact_damping"],
        )
        yield model.update(np.array(k["q"]), np.array(k["v"])), request


def test_soft_qp_answers_noisy_states_whose_exact_qp_is_infeasible(model: RobotModel) -> None:
    """Issue #17: on noisy states that made the exact QP infeasible (an exact solver, DAQP,
    agrees), the soft QP answers with slack: a solved tick, torques within the effort limits,
    the equations of motion the QP holds (the floating base's 6 rows and the legs' 12: the
    leg torques are M qdd + h - J^T lambda, not clipped), the wrenches in their cones, and
    the slack reported. (The upper body's compensation torques are computed, then clipped: a
    soft tick's base accelerations can ask more of them than their limits, and the servo
    holds those joints.)"""
    for state, request in _recorded_infeasible_states(model):
        exact = WholeBodyController(model, friction=1.0, params=replace(WbcParams(), solver="daqp"))
        exact.solve(state, request)
        assert exact.workspace.last_code is QPStatus.PRIMAL_INFEASIBLE, exact.workspace.last_status
        wbc = WholeBodyController(model, friction=1.0)
        result = wbc.solve(state, request)
        assert result.solved and result.slack is not None, result.status
        assert wbc.workspace.last_code in INFEASIBLE
        assert min(result.slack) >= 0.0 and max(result.slack) > 1e-3  # an infeasible QP needs slack
        qdd, tau, lam = result.joint_accelerations, result.torques, result.wrench_sole_local
        rhs = np.concatenate([np.zeros(6), tau]) + sum(state.jacobian_sole_local[s].T @ lam[s] for s in SIDES)
        lhs = state.mass_matrix @ qdd + state.nonlinear_effects
        held = np.concatenate([np.arange(6), model.leg_v_indices])
        assert np.max(np.abs(lhs - rhs)[held]) < 1e-3 * np.max(np.abs(state.nonlinear_effects))
        assert np.all(np.abs(tau) <= model.effort_limit)
        cone = contact_wrench_matrix(1.0)
        for side in SIDES:
            assert np.all(cone @ lam[side] >= -1e-3 * max(1.0, lam[side][2]))
        # the reported contact slack is the stance feet's acceleration residual of the answer
        residual = max(
            np.abs(
                state.jacobian_sole_local[s] @ qdd
                + state.bias_sole_local[s]
                + request.contact_damping * state.velocity_sole_local[s]
            ).max()
            for s in SIDES
            if request.in_contact[s]
        )
        assert residual == pytest.approx(result.slack[0], rel=1e-6, abs=1e-9)


def test_soft_qp_is_used_only_when_the_exact_qp_is_infeasible(model: RobotModel) -> None:
    """A solvable tick has no slack; a solver error (iterations run out) answered by the soft
    QP is still a failure: qp_failures counts solver errors, qp_slack_ticks infeasibility."""
    state, request = _state(model, 1), _request("left", np.random.default_rng(1))
    wbc = WholeBodyController(model, friction=1.0, params=replace(WbcParams(), backup_solver="none"))
    good = wbc.solve(state, request)
    assert good.solved and good.slack is None
    wbc.workspace.problem.update_settings(max_iter=1)
    failed = wbc.solve(_state(model, 3), _request("left", np.random.default_rng(2)))
    assert wbc.workspace.last_code is QPStatus.MAX_ITER_REACHED
    assert not failed.solved and failed.slack is not None  # answered by the soft QP, but a failure


def test_backup_solver_answers_when_the_solver_gives_up(model: RobotModel) -> None:
    """OSQP out of iterations is no verdict: the backup (DAQP, cold) solves the same exact QP,
    a solved tick without slack whose torques are DAQP's own answer to that QP."""
    state, request = _state(model, 3), _request("left", np.random.default_rng(2))
    wbc = WholeBodyController(model, friction=1.0)
    wbc.solve(_state(model, 1), _request("left", np.random.default_rng(1)))
    wbc.workspace.problem.update_settings(max_iter=1)
    result = wbc.solve(state, request)
    assert wbc.workspace.last_code is QPStatus.MAX_ITER_REACHED
    assert result.solved and result.backup and result.slack is None
    reference = WholeBodyController(model, friction=1.0, params=replace(WbcParams(), solver="daqp"))
    expected = reference.solve(state, request)
    assert expected.solved and not expected.backup  # DAQP as the solver has no backup
    np.testing.assert_allclose(result.torques, expected.torques, atol=1e-6)


def test_backup_solver_certifies_infeasibility_for_the_soft_qp(model: RobotModel) -> None:
    """With OSQP stopped after one iteration on both QPs, a recorded infeasible state still
    becomes a slack tick: the backup certifies the exact QP infeasible and answers the soft one."""
    tight = replace(WbcParams(), qp=replace(WbcParams().qp, max_iter=1))
    for state, request in _recorded_infeasible_states(model):
        wbc = WholeBodyController(model, friction=1.0, params=tight)
        result = wbc.solve(state, request)
        assert wbc.workspace.last_code is QPStatus.MAX_ITER_REACHED
        assert wbc.backup_workspace.last_code is QPStatus.PRIMAL_INFEASIBLE
        assert result.solved and result.backup and result.slack is not None and max(result.slack) > 1e-3
        assert np.all(np.abs(result.torques) <= model.effort_limit)
        none = WholeBodyController(model, friction=1.0, params=replace(tight, backup_solver="none"))
        assert not none.solve(state, request).solved  # without the backup: a failure
