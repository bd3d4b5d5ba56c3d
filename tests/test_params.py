"""Every controller parameter in the experiment file: the schema is derived from the plain
dataclasses the controllers take, its defaults are theirs, and each one is reachable by
``--set`` (and so by ``sweep --param``), range-checked and documented."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from walkctl.config import ConfigError, load_experiment, parameter_rows
from walkctl.control.params import ControllerParams, PDGains

ROOT = Path(__file__).resolve().parents[1]
WALK = ROOT / "experiments" / "walk.yaml"


def test_schema_defaults_are_the_dataclass_defaults() -> None:
    params = load_experiment(WALK, ["controller.v_ref=[0.0,0.0]"]).controller.to_params()
    assert params == ControllerParams()


def test_every_parameter_is_settable_and_reaches_the_dataclasses() -> None:
    rows = list(parameter_rows())
    assert len(rows) > 40
    for path, default, _unit, _doc, bounds in rows:
        if isinstance(default, bool):
            value = not default
        elif isinstance(default, str):
            value = {"left": "right", "right": "left", "osqp": "daqp", "daqp": "osqp", "settle_mean": "first"}[default]
        elif isinstance(default, tuple):
            value = [x + 0.05 for x in default]
        elif default is None:  # an optional setting left to the solver
            value = 1
        else:
            hi = bounds.get("le", bounds.get("lt", default + 1.0))
            value = (default + hi) / 2 if hi > default else default / 2
            if isinstance(default, int):
                value = int(value)
        params = load_experiment(WALK, [f"{path}={value!r}".replace("True", "true").replace("False", "false")])
        node = params.controller.to_params()
        for key in path.split(".")[1:]:
            node = getattr(node, key)
        expected = tuple(value) if isinstance(value, list) else value
        assert node == pytest.approx(expected) if isinstance(expected, float) else node == expected, path


def test_pd_gains_are_critically_damped_by_default() -> None:
    params = load_experiment(WALK, ["controller.gains.walk.torso.kp=64"]).controller.to_params()
    assert params.gains.walk.torso == PDGains(64.0)
    assert params.gains.walk.torso.kd == 16.0
    over = load_experiment(WALK, ["controller.gains.walk.torso={kp: 64, damping_ratio: 2}"]).controller.to_params()
    assert over.gains.walk.torso.kd == 32.0


@pytest.mark.parametrize(
    ("assignment", "expected"),
    [
        ("controller.gains.walk.swing_hieght=0.1", "controller.gains.walk.swing_hieght: unknown field"),
        ("controller.gains.walk.swing_height=-0.1", "controller.gains.walk.swing_height: Input should be greater"),
        ("controller.mpc.limits.forward=abc", "controller.mpc.limits.forward: Input should be a valid number"),
        ("controller.gains.gait.first_stance=middle", "controller.gains.gait.first_stance: Input should be 'left'"),
        ("controller.gains.stand.com.kp=0", "controller.gains.stand.com.kp: Input should be greater than 0"),
        ("controller.mpc.solver=gurobi", "controller.mpc.solver: Input should be 'osqp' or 'daqp'"),
        ("controller.wbc.solver=qpoases", "controller.wbc.solver: Input should be 'osqp' or 'daqp'"),
        # the footstep QP's OSQP settings were controller.mpc.solver until the solver became a choice
        ("controller.mpc.solver.max_iter=100", "OSQP settings moved to controller.mpc.qp"),
        ("controller.mpc.solver={eps_abs: 0.001}", "controller.mpc.solver: expected 'osqp' or 'daqp'"),
    ],
)
def test_bad_parameters_name_the_field(assignment: str, expected: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_experiment(WALK, [assignment])
    assert expected in str(err.value)


def test_solvers_reach_the_workspaces_and_the_mpc() -> None:
    from walkctl.control.controller import build_controller
    from walkctl.control.qp import DAQPProblem
    from walkctl.robot.model import RobotModel

    exp = load_experiment(WALK, ["controller.wbc.solver=daqp", "controller.mpc.qp.max_iter=123"])
    params = exp.controller.to_params()
    assert params.wbc.solver == "daqp" and params.mpc.solver == "osqp" and params.mpc.qp.max_iter == 123
    controller = build_controller(RobotModel(), params, exp.world.friction)
    assert controller.mpc.solver == "osqp" and controller.mpc.settings.max_iter == 123
    model = controller.model
    controller.wbc.solve(model.update(model.standing_configuration(), np.zeros(model.nv)), _standing_request())
    assert isinstance(controller.wbc.workspace.problem, DAQPProblem)
    assert controller.wbc.relaxed_workspace.solver == "daqp"
    mpc = build_controller(
        RobotModel(), load_experiment(WALK, ["controller.mpc.solver=daqp"]).controller.to_params(), 1.0
    )
    assert mpc.mpc.solver == "daqp" and mpc.wbc.params.solver == "osqp"


def _standing_request():
    from walkctl.control.wbc.controller import WbcRequest

    return WbcRequest({"left": True, "right": True}, np.zeros(3), np.zeros(3), {})


def test_docs_hold_the_parameter_table_of_the_code() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("document_params", ROOT / "scripts" / "document_params.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / "docs" / "experiment-file.md").read_text()
    assert module.BEGIN in text and module.END in text
    assert module.document(text) == text, "run: python scripts/document_params.py --write"
    for path, *_ in parameter_rows():
        assert f"`{path}`" in text


def test_parameter_dataclasses_are_frozen() -> None:
    params = ControllerParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.gains.walk.swing_height = 0.1  # type: ignore[misc]
