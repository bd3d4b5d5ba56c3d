"""walkctl.sim."""
