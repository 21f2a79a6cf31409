"""Tests for phonglab.geometry.objects: transforms and the validation of objects."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from helpers.rays import ray, triangle_mesh
from phonglab.errors import InputError
from phonglab.geometry.objects import Box, Mesh, Plane, Sphere, Transform
from phonglab.geometry.trace import trace

TEAPOT = Path(__file__).resolve().parents[2] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"


class TestTransform:
    def test_identity(self):
        np.testing.assert_array_equal(Transform().matrix, np.eye(4))

    def test_rotation_convention(self):
        # Rz @ Ry @ Rx: rotate about x first, then y, then z (fixed axes)
        matrix = Transform(rotate=(90.0, 90.0, 0.0)).matrix[:3, :3]
        np.testing.assert_allclose(matrix @ (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), atol=1e-15)
        np.testing.assert_allclose(matrix @ (0.0, 1.0, 0.0), (1.0, 0.0, 0.0), atol=1e-15)
        np.testing.assert_allclose(
            Transform(rotate=(0.0, 0.0, 90.0)).matrix[:3, :3] @ (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), atol=1e-15
        )

    def test_order_scale_rotate_translate(self):
        transform = Transform(translate=(1.0, 2.0, 3.0), rotate=(0.0, 0.0, 90.0), scale=(2.0, 1.0, 1.0))
        np.testing.assert_allclose(transform.matrix @ (1.0, 0.0, 0.0, 1.0), (1.0, 4.0, 3.0, 1.0), atol=1e-15)
        np.testing.assert_allclose(transform.object_from_world @ transform.matrix, np.eye(4), atol=1e-15)

    def test_scalar_scale(self):
        assert Transform(scale=2.0).scale == (2.0, 2.0, 2.0)

    def test_translated_scaled_sphere(self):
        sphere = Sphere((0.0, 0.0, 0.0), 1.0, transform=Transform(translate=(1.0, 2.0, 3.0), scale=2.0))
        hit = ray([sphere], (1.0, 2.0, 10.0), (0.0, 0.0, -1.0))
        assert hit.t[()] == pytest.approx(5.0, rel=1e-15)
        np.testing.assert_allclose(hit.P, (1.0, 2.0, 5.0), atol=1e-14)
        np.testing.assert_allclose(hit.N, (0.0, 0.0, 1.0), atol=1e-15)

    def test_ellipsoid_normal_uses_inverse_transpose(self):
        ellipsoid = Sphere((0.0, 0.0, 0.0), 1.0, transform=Transform(scale=(2.0, 1.0, 1.0)))
        point = np.array([math.sqrt(2.0), math.sqrt(0.5), 0.0])  # x^2/4 + y^2 = 1
        normal = np.array([1.0, 2.0, 0.0]) / math.sqrt(5.0)
        hit = ray([ellipsoid], point + 5.0 * normal, -normal)
        assert hit.t[()] == pytest.approx(5.0, rel=1e-12)
        np.testing.assert_allclose(hit.P, point, atol=1e-12)
        np.testing.assert_allclose(hit.N, normal, atol=1e-12)

    def test_rotated_translated_mesh(self):
        mesh = triangle_mesh(transform=Transform(translate=(0.0, 5.0, 0.0), rotate=(90.0, 0.0, 0.0)))
        # +z face normal rotated about x by 90 degrees points along -y
        hit = ray([mesh], (0.2, -3.0, 0.3), (0.0, 1.0, 0.0))
        assert hit.mask[()] and hit.front_facing[()]
        assert hit.t[()] == pytest.approx(8.0, abs=1e-12)
        np.testing.assert_allclose(hit.P, (0.2, 5.0, 0.3), atol=1e-12)
        np.testing.assert_allclose(hit.N, (0.0, -1.0, 0.0), atol=1e-12)
        np.testing.assert_allclose(hit.Ng, (0.0, -1.0, 0.0), atol=1e-12)

    def test_non_uniform_scale_mesh_normal(self):
        # a triangle in the plane x + z = 0 has normal (1, 0, 1); scaling x by 2 gives x/2 + z = 0
        vertices = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 1.0]])
        mesh = Mesh(vertices, np.array([[0, 1, 2]]), transform=Transform(scale=(2.0, 1.0, 1.0)))
        expected = np.array([1.0, 0.0, 2.0]) / math.sqrt(5.0)
        hit = ray([mesh], (-0.4 + 3.0 * expected[0], 0.0, 0.2 + 3.0 * expected[2]), -expected)
        assert hit.mask[()]
        np.testing.assert_allclose(hit.Ng, expected, atol=1e-7)
        np.testing.assert_allclose(hit.N, expected, atol=1e-7)
        assert hit.t[()] == pytest.approx(3.0, abs=1e-9)

    def test_mirror_scale_keeps_outward_normals(self):
        sphere = Sphere((0.0, 0.0, 0.0), 1.0, transform=Transform(scale=(-1.0, 1.0, 1.0)))
        hit = ray([sphere], (5.0, 0.0, 0.0), (-1.0, 0.0, 0.0))
        np.testing.assert_allclose(hit.N, (1.0, 0.0, 0.0), atol=1e-15)
        box = Box((0.0, 0.0, 0.0), (2.0, 2.0, 2.0), transform=Transform(scale=(-1.0, 1.0, 1.0)))
        hit = ray([box], (5.0, 0.1, 0.2), (-1.0, 0.0, 0.0))
        np.testing.assert_allclose(hit.N, (1.0, 0.0, 0.0), atol=1e-15)
        assert hit.front_facing[()]


class TestValidation:
    @pytest.mark.parametrize(
        ("factory", "field"),
        [
            (lambda: Sphere((0.0, 0.0, 0.0), -1.0), "radius"),
            (lambda: Sphere((0.0, 0.0, 0.0), 0.0), "radius"),
            (lambda: Sphere((0.0, 0.0, 0.0), float("nan")), "radius"),
            (lambda: Sphere((0.0, float("inf"), 0.0), 1.0), "center"),
            (lambda: Sphere((0.0, 0.0, 0.0), 1.0, material_id=-1), "material_id"),
            (lambda: Sphere((0.0, 0.0, 0.0), 1.0, back_material_id=-2), "back_material_id"),
            (lambda: Sphere((0.0, 0.0, 0.0), 1.0, material_id=1.5), "material_id"),
            (lambda: Plane((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), "normal"),
            (lambda: Plane((0.0, 0.0, float("nan")), (0.0, 0.0, 1.0)), "point"),
            (lambda: Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), size=(0.0, 1.0)), "size"),
            (lambda: Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), size=(1.0,)), "size"),
            (lambda: Box((0.0, 0.0, 0.0), (1.0, 0.0, 1.0)), "size"),
            (lambda: Box((0.0, 0.0, 0.0), (1.0, -1.0, 1.0)), "size"),
            (lambda: Transform(scale=0.0), "scale"),
            (lambda: Transform(rotate=(0.0, float("nan"), 0.0)), "rotate"),
            (lambda: Transform(translate=(1.0, 2.0)), "translate"),
            (lambda: Mesh(np.zeros((3, 2)), np.array([[0, 1, 2]])), "vertices"),
            (lambda: Mesh(np.full((3, 3), np.nan), np.array([[0, 1, 2]])), "vertices"),
            (lambda: Mesh(np.zeros((3, 3)), np.array([[0, 1, 3]])), "faces"),
            (lambda: Mesh(np.zeros((3, 3)), np.array([[0.0, 1.0, 2.0]])), "faces"),
            (lambda: Mesh(np.eye(3), np.array([[0, 1, 2]]), vertex_normals=np.ones((2, 3))), "vertex_normals"),
        ],
    )
    def test_bad_values_name_the_field(self, factory, field):
        with pytest.raises(InputError) as info:
            factory()
        assert info.value.key == field

    def test_message_names_value(self):
        with pytest.raises(ValueError, match="-2.5"):
            Sphere((0.0, 0.0, 0.0), -2.5)

    def test_trace_shape_mismatch(self):
        with pytest.raises(ValueError, match="origins"):
            trace([Sphere((0.0, 0.0, 0.0), 1.0)], np.zeros((4, 3)), np.zeros((5, 3)))

    def test_unknown_object(self):
        with pytest.raises(ValueError, match=r"objects\[1\]"):
            trace([Sphere((0.0, 0.0, 0.0), 1.0), "teapot"], np.zeros(3), np.ones(3))
