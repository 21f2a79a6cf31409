"""Scene files shared by tests: the smallest scene the loader accepts."""

MINIMAL_SPHERE = """
[camera]
position = [0, 0, 5]

[materials.red]
diffuse = [1, 0, 0]

[[lights]]
type = "point"
position = [0, 2, 2]

[[objects]]
type = "sphere"
material = "red"
"""
"""A red sphere at the origin, one point light, the camera on +z: every required key and nothing else."""
