"""The walk's command over time: ``controller.v_ref`` and ``controller.yaw_rate``, changed by the
``controller.commands`` schedule, each change ramped.

A command is an average velocity in the heading frame (x forward, y left) [m/s] and a heading
rate [rad/s, + turns left]. The walk starts from rest at ``walk_start``; from then on each
change (the first command, and every later entry) moves the velocity linearly to its new value
at ``v_rate`` [m/s^2] on the axis that changes most (both axes arrive together, as the paper's
start from rest does) and the heading rate at ``yaw_rate_rate`` [rad/s^2]. An entry's omitted
fields keep their values; entries before the walk starts take effect when it starts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkctl.control.params import Command


@dataclass(frozen=True)
class _Segment:
    start: float  # [s] when the ramp to ``velocity``/``yaw_rate`` begins
    velocity_from: np.ndarray  # (2,) [m/s] the command when it begins
    velocity: np.ndarray  # (2,) [m/s] its target
    yaw_rate_from: float  # [rad/s]
    yaw_rate: float  # [rad/s]


class CommandSchedule:
    """``at(time)``: the ramped (v_ref in the heading frame, yaw rate) at ``time`` [s]."""

    def __init__(
        self,
        v_ref: tuple[float, float],
        yaw_rate: float,
        commands: tuple[Command, ...],
        walk_start: float,
        v_rate: float,
        yaw_rate_rate: float,
    ) -> None:
        self.v_rate, self.yaw_rate_rate, self.walk_start = v_rate, yaw_rate_rate, walk_start
        targets: list[tuple[float, np.ndarray, float]] = [(walk_start, np.asarray(v_ref, float), float(yaw_rate))]
        for command in commands:
            _, velocity, rate = targets[-1]
            if command.v_ref is not None:
                velocity = np.asarray(command.v_ref, float)
            if command.yaw_rate is not None:
                rate = float(command.yaw_rate)
            start = max(command.at, walk_start)
            if start <= targets[-1][0]:  # before (or at) the walk's start: replaces the target
                targets[-1] = (targets[-1][0], velocity, rate)
            else:
                targets.append((start, velocity, rate))
        self._segments: list[_Segment] = []
        velocity_now, rate_now = np.zeros(2), 0.0
        for start, velocity, rate in targets:
            if self._segments:
                velocity_now, rate_now = self._value(self._segments[-1], start)
            self._segments.append(_Segment(start, velocity_now, velocity, rate_now, rate))
        self._starts = np.array([s.start for s in self._segments])

    @property
    def turns(self) -> bool:
        """Whether any command asks for a heading rate (else the heading frame is the world's)."""
        return any(s.yaw_rate != 0.0 for s in self._segments)

    def _value(self, segment: _Segment, time: float) -> tuple[np.ndarray, float]:
        elapsed = max(time - segment.start, 0.0)
        change = segment.velocity - segment.velocity_from
        span = float(np.max(np.abs(change)))
        blend = 1.0 if span == 0.0 else min(1.0, self.v_rate * elapsed / span)
        velocity = segment.velocity_from + change * blend
        rate_change = segment.yaw_rate - segment.yaw_rate_from
        if rate_change == 0.0:
            rate = segment.yaw_rate
        else:
            rate = segment.yaw_rate_from + rate_change * min(1.0, self.yaw_rate_rate * elapsed / abs(rate_change))
        return velocity, rate

    def at(self, time: float) -> tuple[np.ndarray, float]:
        """(v_ref [m/s, heading frame], yaw rate [rad/s]) at ``time``; zero before the walk."""
        if time < self.walk_start:
            return np.zeros(2), 0.0
        index = int(np.searchsorted(self._starts, time, side="right")) - 1
        return self._value(self._segments[index], time)
