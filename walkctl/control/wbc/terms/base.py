"""What a term of the whole-body QP is, and the typed pieces a dense build returns.

A **task** is a weighted least-squares block  w ||A x - b||^2  on x (``layout.py``). It states
its rows by calling an ``ObjectiveSink`` once per block, in one of two shapes:

- ``jacobian_rows(J, b, w)``: A = J's columns of the variables (the base and the legs), b;
- ``diagonal_rows(columns, b, w)``: A = identity on a contiguous slice of x (b = None: zero);
- ``quadratic(columns, Q)``: the form x[columns]^T Q x[columns] of a symmetric PSD Q (a cost
  that is not a list of rows, such as ``internal_wrench.InternalWrench``; wrench columns only).

The sink decides what to do with them: ``problem.DenseObjective`` builds the dense
H = 2 A^T W A, c = -2 A^T W b of the readable reference, ``assembly.Assembly`` adds the same
numbers into OSQP's preallocated value arrays. A task therefore writes its rows once, and
adding one is a new term and its weight.

A **constraint** is a fixed block of rows  lower <= G x <= upper: it declares its number of
rows, its G for a state (the dense reference; the per-tick values of G are gathered from it,
``assembly.py``), the bounds that depend only on the support and the form (exact or relaxed)
and the bounds it writes every tick, both in place into views of its own rows.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import RobotState


class TaskRows(NamedTuple):
    A: np.ndarray  # (k, n)
    b: np.ndarray  # (k,)


class Objective(NamedTuple):
    H: np.ndarray  # (n, n), symmetric positive semi-definite
    c: np.ndarray  # (n,)


class Constraint(NamedTuple):
    G: np.ndarray  # (k, n)
    lower: np.ndarray  # (k,)
    upper: np.ndarray  # (k,)


def weighted(rows: TaskRows, weight: float | np.ndarray) -> Objective:
    """w ||A x - b||^2 -> H = 2 A^T W A, c = -2 A^T W b (the 1/2 of OSQP's form folded in)."""
    wa = rows.A.T * weight
    return Objective(2.0 * wa @ rows.A, -2.0 * wa @ rows.b)


class ObjectiveSink(Protocol):
    def jacobian_rows(self, jacobian: np.ndarray, target: np.ndarray, weight: float) -> None:
        """w ||J_active qdd - target||^2 for a (k, nv) Jacobian J of the model's velocity."""

    def diagonal_rows(self, columns: slice, target: np.ndarray | None, weight: float) -> None:
        """w ||x[columns] - target||^2 (target None: zero)."""

    def quadratic(self, columns: slice, Q: np.ndarray) -> None:
        """x[columns]^T Q x[columns] for a symmetric positive semi-definite Q (H += 2 Q)."""


class Task(Protocol):
    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        """State this tick's rows (none, one or several blocks) to the sink."""


class ConstraintTerm(Protocol):
    n_rows: int

    def matrix(self, state: RobotState) -> np.ndarray:
        """G (n_rows, n) for this state: entries of M, of a sole Jacobian (possibly negated), or
        constants; nothing else (``assembly.py`` gathers the per-tick values from M and J)."""

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        """The bounds that depend only on the support and the form, into zero-filled views."""

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        """This tick's bounds, over the constant ones (views of this term's rows)."""
