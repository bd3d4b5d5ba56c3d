"""``controller.mode: walk``: the phase logic (``controller``), the ground estimator
(``ground``) and the swing-foot control (``swing``)."""

from walkctl.control.walking.controller import WalkController

__all__ = ["WalkController"]
