"""walkctl.robot."""
