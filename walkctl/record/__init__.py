"""walkctl.record."""
