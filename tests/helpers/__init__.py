"""Shared test helpers: independent references (the slide formulas in plain Python, Mesa through OSMesa)."""
