"""The fixed-period state machine (Sec. III): left and right single support of duration T,
no double support, after a clean start from standing.

    [0, settle)                 stand: double support, CoM held between the feet
    [settle, settle + shift)    weight shift: the CoM moves over the first stance foot
    then step k = 0, 1, ...     single support on the left (k even) or right (k odd) foot

The first step lasts T/2: the weight shift leaves the CoM at rest at the LIPM's apex over the
first stance foot, which is the middle of a single-support phase, so the first step is the
second half of one and the walk starts on the natural LIPM orbit (no impulsive start).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Mode(Enum):
    STAND = "stand"
    SHIFT = "shift"
    WALK = "walk"


def other(side: str) -> str:
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class Phase:
    mode: Mode
    time_in_mode: float  # [s] since the mode (or, walking, the current step) began
    step: int = -1  # walking: index of the current single-support step
    stance: str | None = None  # walking: "left" | "right"
    remaining: float = 0.0  # walking: time left in this step [s]


@dataclass(frozen=True)
class Gait:
    step_period: float  # T [s]
    settle: float = 0.5  # [s]
    shift: float = 1.0  # [s]
    first_stance: str = "left"

    @property
    def walk_start(self) -> float:
        return self.settle + self.shift

    def step_duration(self, step: int) -> float:
        return self.step_period / 2 if step == 0 else self.step_period

    def phase(self, time: float) -> Phase:
        if time < self.settle:
            return Phase(Mode.STAND, time)
        if time < self.walk_start:
            return Phase(Mode.SHIFT, time - self.settle)
        elapsed = time - self.walk_start
        half = self.step_period / 2
        if elapsed < half:
            return Phase(Mode.WALK, elapsed, 0, self.first_stance, half - elapsed)
        step = 1 + int((elapsed - half) / self.step_period + 1e-9)
        in_step = elapsed - half - (step - 1) * self.step_period
        stance = self.first_stance if step % 2 == 0 else other(self.first_stance)
        return Phase(Mode.WALK, in_step, step, stance, self.step_period - in_step)


class StepClock:
    """The walking steps of a :class:`Gait` whose current step may be given another duration
    while it lasts (step timing adaptation, ``controller.mpc.step_timing``). Each step starts
    when the one before ends and lasts its nominal ``Gait.step_duration`` until
    :meth:`set_duration` says otherwise. Before the walk, and in the paper's fixed-period mode
    (no clock at all), the phase is ``Gait.phase``'s.

    ``phase`` must be called with non-decreasing times (once per control tick)."""

    def __init__(self, gait: Gait) -> None:
        self.gait = gait
        self.index = -1  # the current step (-1: not walking yet)
        self.start = 0.0  # [s] when it began
        self.duration = 0.0  # [s] how long it lasts

    def phase(self, time: float) -> Phase:
        gait = self.gait
        if time < gait.walk_start:
            return gait.phase(time)
        if self.index < 0:
            self.index, self.start, self.duration = 0, gait.walk_start, gait.step_duration(0)
        while time >= self.start + self.duration - 1e-9:  # the step is over: the next begins
            self.start += self.duration
            self.index += 1
            self.duration = gait.step_duration(self.index)
        in_step = time - self.start
        stance = gait.first_stance if self.index % 2 == 0 else other(gait.first_stance)
        return Phase(Mode.WALK, in_step, self.index, stance, self.duration - in_step)

    def set_duration(self, duration: float) -> None:
        """The current step now lasts ``duration`` [s] from its start."""
        self.duration = duration
