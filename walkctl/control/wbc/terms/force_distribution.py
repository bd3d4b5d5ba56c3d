"""||lambda_side||^2 on each foot's wrench: a small regularisation on every foot, plus on a
stance foot the paper's double-support force distribution (after Whitman), a weight in
proportion to the CoM's horizontal distance from that foot, so that the nearer foot carries
more."""

from __future__ import annotations

import math

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import SIDES, RobotState


def force_distribution_weights(
    position_com_in_world: np.ndarray,
    sole_positions_in_world: dict[str, np.ndarray],
    min_distance: float,
) -> dict[str, float]:
    """Each foot's share of the CoM's horizontal distances to the feet [-]; half each when the
    distances sum below ``min_distance`` [m]."""
    com = position_com_in_world[:2]
    distance = {}
    for side, p in sole_positions_in_world.items():
        d = com - p[:2]
        distance[side] = math.sqrt(d.dot(d))  # as np.linalg.norm
    total = sum(distance.values())
    if total < min_distance:
        return dict.fromkeys(distance, 0.5)
    return {s: d / total for s, d in distance.items()}


class WrenchRegularization:
    def __init__(self, layout: Layout, regularization: float, distribution: float, min_distance: float) -> None:
        self.columns = {side: layout.wrench(side) for side in SIDES}
        self.regularization, self.distribution, self.min_distance = regularization, distribution, min_distance

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        soles = {s: state.transform_sole_to_world[s].translation for s in SIDES}
        share = force_distribution_weights(state.position_com_in_world, soles, self.min_distance)
        for side in SIDES:
            if request.in_contact[side]:
                weight = self.regularization + self.distribution * share[side]
            else:
                weight = self.regularization
            sink.diagonal_rows(self.columns[side], None, weight)
