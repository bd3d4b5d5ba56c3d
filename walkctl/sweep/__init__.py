"""walkctl.sweep."""
