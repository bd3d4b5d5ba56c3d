"""walkctl.control."""
