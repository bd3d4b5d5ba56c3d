"""walkctl.control.wbc."""
