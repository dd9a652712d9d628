"""tilemover: lower_bounds."""
