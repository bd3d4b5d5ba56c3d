"""The controller behind one call: observation -> joint torques (Pinocchio order).

Imports neither a simulator, nor Rerun, nor the experiment-file schema: ``build_controller``
takes the plain :class:`~walkctl.control.params.ControllerParams` (``ControllerConfig.to_params``
builds them from a validated experiment) and picks the controller for ``params.mode``.
"""

from __future__ import annotations

from walkctl.control.estimator import FilteredController, StateFilter, StatePredictor
from walkctl.control.params import ControllerParams
from walkctl.control.stand import StandController
from walkctl.control.types import Controller, ControlOutput
from walkctl.control.walking import WalkController
from walkctl.control.wbc.controller import WholeBodyController
from walkctl.robot.model import RobotModel

__all__ = ["ControlOutput", "Controller", "build_controller"]


def build_controller(model: RobotModel, params: ControllerParams, friction: float, timestep: float = 0.001):
    """The controller for ``params.mode``: ``stand`` (double-support balance) or ``walk``,
    reading its observations through the state filter and its prediction over a known latency
    (``params.state_filter``)."""
    wbc = WholeBodyController(model, friction, params.wbc)
    if params.mode == "stand":
        inner = StandController(model, wbc, params.gains.stand)
    else:
        inner = WalkController(model, wbc, params, timestep)
    state_filter = StateFilter(params.state_filter, timestep)
    predictor = StatePredictor(model.model, params.state_filter.latency, timestep)
    if not (state_filter.enabled or predictor.enabled):
        return inner
    rate_prediction = params.state_filter.rate_prediction and state_filter.enabled
    return FilteredController(
        inner, state_filter, predictor if predictor.enabled else None, rate_prediction, predictor.ticks
    )
