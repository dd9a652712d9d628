"""tilemover: heuristics."""
