"""Tests for phonglab.geometry.trace: nearest hits, normals and G-buffers of spheres, planes, boxes and meshes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from helpers.rays import ray, triangle_mesh
from phonglab.geometry.camera import PerspectiveCamera, generate_rays
from phonglab.geometry.meshes import load_mesh
from phonglab.geometry.objects import Box, Mesh, Plane, Sphere, Transform, plane_axes
from phonglab.geometry.trace import Tracer, trace

TEAPOT = Path(__file__).resolve().parents[2] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"


class TestSphere:
    def test_head_on_hit_is_exact(self):
        hit = ray([Sphere((0.0, 0.0, 0.0), 1.0, material_id=3)], (0.0, 0.0, 5.0), (0.0, 0.0, -1.0))
        assert hit.t[()] == 4.0
        np.testing.assert_array_equal(hit.P, (0.0, 0.0, 1.0))
        np.testing.assert_array_equal(hit.N, (0.0, 0.0, 1.0))
        np.testing.assert_array_equal(hit.Ng, (0.0, 0.0, 1.0))
        np.testing.assert_array_equal(hit.V, (0.0, 0.0, 1.0))
        assert hit.mask[()] and hit.front_facing[()]
        assert hit.material_id[()] == 3 and hit.back_material_id[()] == -1
        assert hit.object_id[()] == 0

    def test_off_axis_normal(self):
        hit = ray([Sphere((1.0, 2.0, 3.0), 2.0)], (1.0 + 1.2, 2.0, 10.0), (0.0, 0.0, -1.0))
        # x offset 1.2 on radius 2: z offset 1.6
        assert hit.t[()] == pytest.approx(10.0 - 3.0 - 1.6, abs=1e-14)
        np.testing.assert_allclose(hit.N, (0.6, 0.0, 0.8), atol=1e-15)
        np.testing.assert_allclose(hit.P, (2.2, 2.0, 4.6), atol=1e-14)

    def test_from_inside_is_back_facing(self):
        hit = ray([Sphere((0.0, 0.0, 0.0), 2.0, back_material_id=7)], (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
        assert hit.t[()] == 2.0
        np.testing.assert_array_equal(hit.N, (0.0, 1.0, 0.0))  # outward, not flipped
        assert not hit.front_facing[()]
        assert hit.back_material_id[()] == 7

    def test_behind_origin_is_missed(self):
        hit = ray([Sphere((0.0, 0.0, 0.0), 1.0)], (0.0, 0.0, 5.0), (0.0, 0.0, 1.0))
        assert not hit.mask[()]
        assert hit.t[()] == math.inf
        assert hit.material_id[()] == -1 and hit.back_material_id[()] == -1 and hit.object_id[()] == -1
        np.testing.assert_array_equal(hit.P, 0.0)
        np.testing.assert_array_equal(hit.N, 0.0)

    def test_grazing_miss(self):
        hit = ray([Sphere((0.0, 0.0, 0.0), 1.0)], (1.0 + 1e-9, 0.0, 5.0), (0.0, 0.0, -1.0))
        assert not hit.mask[()]


class TestPlane:
    def test_infinite_plane_far_hit(self):
        floor = Plane((0.0, -1.0, 0.0), (0.0, 2.0, 0.0), material_id=2)
        hit = ray([floor], (1000.0, 4.0, -3.0), (0.0, -1.0, 0.0))
        assert hit.t[()] == 5.0
        np.testing.assert_array_equal(hit.P, (1000.0, -1.0, -3.0))
        np.testing.assert_array_equal(hit.N, (0.0, 1.0, 0.0))
        assert hit.front_facing[()] and hit.material_id[()] == 2

    def test_infinite_plane_oblique_and_from_behind(self):
        plane = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), back_material_id=5)
        hit = ray([plane], (0.0, 0.0, -2.0), (1.0, 0.0, 1.0))
        assert hit.t[()] == pytest.approx(2.0 * math.sqrt(2.0), rel=1e-15)
        np.testing.assert_allclose(hit.P, (2.0, 0.0, 0.0), atol=1e-15)
        assert not hit.front_facing[()] and hit.back_material_id[()] == 5

    def test_parallel_ray_misses(self):
        hit = ray([Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))], (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))
        assert not hit.mask[()]

    def test_plane_axes(self):
        u, v = plane_axes((0.0, 0.0, 1.0))
        np.testing.assert_allclose(u, (1.0, 0.0, 0.0))
        np.testing.assert_allclose(v, (0.0, 1.0, 0.0))
        u, v = plane_axes((0.0, 1.0, 0.0))
        np.testing.assert_allclose(u, (1.0, 0.0, 0.0))
        np.testing.assert_allclose(v, (0.0, 0.0, -1.0))
        u, v = plane_axes((1.0, 0.0, 0.0))
        np.testing.assert_allclose(u, (0.0, 0.0, 1.0))
        np.testing.assert_allclose(v, (0.0, -1.0, 0.0))
        for normal in [(1.0, 2.0, 3.0), (-0.95, 0.1, 0.0)]:
            u, v = plane_axes(normal)
            n = np.asarray(normal) / np.linalg.norm(normal)
            np.testing.assert_allclose(np.cross(u, v), n, atol=1e-15)

    @pytest.mark.parametrize(
        ("x", "y", "hits"),
        [(0.0, 0.0, True), (0.99, 0.49, True), (-0.99, -0.49, True), (1.01, 0.0, False), (0.0, 0.51, False)],
    )
    def test_rectangle_extent(self, x, y, hits):
        rectangle = Plane((0.0, 0.0, 1.0), (0.0, 0.0, 1.0), size=(2.0, 1.0), material_id=4)
        hit = ray([rectangle], (x, y, 3.0), (0.0, 0.0, -1.0))
        assert hit.mask[()] == hits
        if hits:
            assert hit.t[()] == pytest.approx(2.0, abs=1e-12)
            np.testing.assert_allclose(hit.P, (x, y, 1.0), atol=1e-12)
            np.testing.assert_array_equal(hit.N, (0.0, 0.0, 1.0))
            assert hit.front_facing[()] and hit.material_id[()] == 4

    def test_rectangle_on_floor_uses_x_and_z(self):
        rectangle = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), size=(4.0, 1.0))
        assert ray([rectangle], (1.9, 1.0, 0.0), (0.0, -1.0, 0.0)).mask[()]
        assert not ray([rectangle], (0.0, 1.0, 0.6), (0.0, -1.0, 0.0)).mask[()]

    def test_rectangle_back_side(self):
        rectangle = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), size=(1.0, 1.0), back_material_id=9)
        hit = ray([rectangle], (0.1, 0.1, -1.0), (0.0, 0.0, 1.0))
        assert hit.mask[()] and not hit.front_facing[()]
        np.testing.assert_array_equal(hit.Ng, (0.0, 0.0, 1.0))
        assert hit.back_material_id[()] == 9


class TestBox:
    @pytest.mark.parametrize("axis", range(3))
    @pytest.mark.parametrize("sign", [1.0, -1.0])
    def test_face_normals_and_distances(self, axis, sign):
        box = Box((1.0, 2.0, 3.0), (2.0, 4.0, 6.0))
        centre = np.array([1.0, 2.0, 3.0])
        half = np.array([1.0, 2.0, 3.0])
        normal = np.zeros(3)
        normal[axis] = sign
        origin = centre + 10.0 * normal + 0.1  # off-centre, away from the diagonals' ends
        origin[axis] = centre[axis] + 10.0 * sign
        hit = ray([box], origin, -normal)
        assert hit.mask[()] and hit.front_facing[()]
        assert hit.t[()] == pytest.approx(10.0 - half[axis], abs=1e-12)
        np.testing.assert_allclose(hit.N, normal, atol=1e-15)
        np.testing.assert_allclose(hit.Ng, normal, atol=1e-15)

    def test_inside_sees_back_faces(self):
        hit = ray([Box((0.0, 0.0, 0.0), (2.0, 2.0, 2.0))], (0.1, 0.2, 0.0), (0.0, 0.0, 1.0))
        assert hit.t[()] == pytest.approx(1.0, abs=1e-12)
        assert not hit.front_facing[()]

    def test_rotated_box_face(self):
        box = Box((0.0, 0.0, 0.0), (2.0, 2.0, 2.0), transform=Transform(rotate=(0.0, 30.0, 0.0)))
        hit = ray([box], (0.0, 0.0, 10.0), (0.0, 0.0, -1.0))
        assert hit.t[()] == pytest.approx(10.0 - 1.0 / math.cos(math.radians(30.0)), rel=1e-12)
        np.testing.assert_allclose(hit.N, (0.5, 0.0, math.sqrt(3.0) / 2.0), atol=1e-12)


class TestMesh:
    def test_flat_normal_is_face_normal(self):
        normals = np.array([[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
        mesh = triangle_mesh(vertex_normals=normals, smooth=False)
        hit = ray([mesh], (0.0, 0.0, 2.0), (0.0, 0.0, -1.0))
        np.testing.assert_array_equal(hit.N, (0.0, 0.0, 1.0))
        np.testing.assert_array_equal(hit.Ng, (0.0, 0.0, 1.0))

    def test_smooth_normal_interpolates_vertex_normals(self):
        normals = np.array([[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
        mesh = triangle_mesh(vertex_normals=normals, smooth=True)
        # at (0.5, -0.5) the barycentric weights are (0.125, 0.625, 0.25)
        hit = ray([mesh], (0.5, -0.5, 2.0), (0.0, 0.0, -1.0))
        unit = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
        expected = 0.125 * unit[0] + 0.625 * unit[1] + 0.25 * unit[2]
        expected /= np.linalg.norm(expected)
        np.testing.assert_allclose(hit.N, expected, atol=1e-6)
        np.testing.assert_array_equal(hit.Ng, (0.0, 0.0, 1.0))
        assert hit.t[()] == 2.0

    def test_smooth_icosphere_normals_approach_sphere(self):
        icosphere = trimesh.creation.icosphere(subdivisions=2)
        smooth = Mesh(icosphere.vertices, icosphere.faces, smooth=True)
        flat = Mesh(icosphere.vertices, icosphere.faces, smooth=False)
        rng = np.random.default_rng(1)
        directions = rng.normal(size=(200, 3))
        directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        origins = -3.0 * directions
        hit_smooth = trace([smooth], origins, directions)
        hit_flat = trace([flat], origins, directions)
        assert hit_smooth.mask.all() and hit_flat.mask.all() and hit_smooth.front_facing.all()
        radial = hit_smooth.P / np.linalg.norm(hit_smooth.P, axis=-1, keepdims=True)
        error_smooth = np.arccos(np.clip(np.sum(hit_smooth.N * radial, -1), -1, 1))
        error_flat = np.arccos(np.clip(np.sum(hit_flat.N * radial, -1), -1, 1))
        assert error_smooth.mean() < 0.5 * error_flat.mean()
        np.testing.assert_allclose(hit_flat.N, hit_flat.Ng)
        # flat normals are the face normals of the faces whose planes hold the hit points
        face_normals = np.asarray(icosphere.face_normals)
        nearest = np.argmax(hit_flat.Ng @ face_normals.T, axis=-1)
        np.testing.assert_allclose(hit_flat.Ng, face_normals[nearest], atol=1e-12)
        corner = icosphere.vertices[icosphere.faces[nearest, 0]]
        np.testing.assert_allclose(np.sum((hit_flat.P - corner) * face_normals[nearest], -1), 0.0, atol=1e-12)

    def test_computed_vertex_normals_are_area_weighted(self):
        # vertex 0 is shared by a triangle of area 2 facing +z and one of area 1 facing -y
        vertices = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -1.0]])
        mesh = Mesh(vertices, np.array([[0, 1, 2], [0, 3, 1]]))
        np.testing.assert_allclose(mesh.vertex_normals[0], np.array([0.0, -1.0, 2.0]) / math.sqrt(5.0), atol=1e-15)
        np.testing.assert_allclose(mesh.vertex_normals[2], (0.0, 0.0, 1.0), atol=1e-15)
        assert not mesh.vertices.flags.writeable

    @pytest.mark.parametrize("suffix", ["obj", "ply", "stl"])
    def test_load_formats(self, tmp_path, suffix):
        icosphere = trimesh.creation.icosphere(subdivisions=1)
        path = tmp_path / f"ball.{suffix}"
        icosphere.export(path)
        mesh = load_mesh(path, smooth=True, material_id=2)
        assert mesh.faces.shape == (80, 3)
        assert mesh.vertices.shape == (42, 3)  # STL's unshared corners are merged
        np.testing.assert_allclose(np.linalg.norm(mesh.vertices, axis=-1), 1.0, atol=1e-6)
        # smooth normals of a welded icosphere point radially
        radial = mesh.vertices / np.linalg.norm(mesh.vertices, axis=-1, keepdims=True)
        assert np.min(np.sum(mesh.vertex_normals * radial, -1)) > 0.99
        hit = ray([mesh], (0.0, 0.0, 3.0), (0.0, 0.0, -1.0))
        assert hit.mask[()] and hit.material_id[()] == 2
        assert hit.t[()] == pytest.approx(2.0, abs=0.1)

    def test_load_keeps_file_normals(self, tmp_path):
        path = tmp_path / "tilted.obj"
        path.write_text(
            "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 1 0 1\nvn 1 0 1\nvn 1 0 1\nf 1//1 2//2 3//3\n"
        )
        mesh = load_mesh(path)
        np.testing.assert_allclose(mesh.vertex_normals, np.full((3, 3), [1.0, 0.0, 1.0]) / math.sqrt(2.0), atol=1e-12)
        hit = ray([mesh], (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
        np.testing.assert_allclose(hit.N, np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0), atol=1e-7)
        flat = ray([load_mesh(path, smooth=False)], (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
        np.testing.assert_array_equal(flat.N, (0.0, 0.0, 1.0))

    def test_two_usemtl_groups_keep_their_file_normals(self, tmp_path):
        # two quads side by side in the plane z = 0, their normals tilted 30° towards ∓x, one `usemtl` each:
        # trimesh loads a scene of two meshes; the file's normals must survive the join
        from phonglab import DirectionalLight, Material, shade

        sin, cos = math.sin(math.radians(30)), math.cos(math.radians(30))
        path = tmp_path / "two.obj"
        path.write_text(
            "v -2 -1 0\nv 0 -1 0\nv 0 1 0\nv -2 1 0\nv 0 -1 0\nv 2 -1 0\nv 2 1 0\nv 0 1 0\n"
            f"vn {sin} 0 {cos}\nvn {-sin} 0 {cos}\n"
            "usemtl a\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\nusemtl b\nf 5//2 6//2 7//2\nf 5//2 7//2 8//2\n"
        )
        mesh = load_mesh(path)
        hits = [ray([mesh], (x, 0.0, 1.0), (0.0, 0.0, -1.0)) for x in (-1.0, 1.0)]
        np.testing.assert_allclose([hit.N for hit in hits], [[sin, 0, cos], [-sin, 0, cos]], atol=1e-7)
        # a light head-on along −z on R_d = 0.8: 0.8 · cos 30° = 0.6928 on each quad, not 0.8
        lit = shade(np.array([hit.P for hit in hits]), np.array([hit.N for hit in hits]),
                    [DirectionalLight((0, 0, -1))], Material(ambient=(0, 0, 0), diffuse=(0.8, 0.8, 0.8)))
        np.testing.assert_allclose(lit, 0.8 * cos, rtol=1e-6)
        assert 0.8 * cos == pytest.approx(0.6928, abs=5e-5)

    def test_missing_file(self, tmp_path):
        path = tmp_path / "nowhere.obj"
        with pytest.raises(ValueError, match="nowhere.obj"):
            load_mesh(path)

    @pytest.mark.parametrize(("name", "text"), [("junk.obj", "hello world\n"), ("junk.xyz", "1 2 3\n")])
    def test_non_mesh_file(self, tmp_path, name, text):
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(ValueError, match=name):
            load_mesh(path)

    def test_teapot_data(self):
        teapot = load_mesh(TEAPOT)
        assert 3000 <= len(teapot.faces) <= 6000
        assert TEAPOT.stat().st_size < 1_000_000
        np.testing.assert_allclose(np.linalg.norm(teapot.vertex_normals, axis=-1), 1.0, atol=1e-5)
        np.testing.assert_allclose(teapot.vertices.min(axis=0)[1], 0.0, atol=1e-6)
        np.testing.assert_allclose(teapot.vertices.max(axis=0)[1], 3.15, atol=1e-6)
        camera = PerspectiveCamera((0.0, 1.5, 8.0), (0.0, 1.5, 0.0), (0.0, 1.0, 0.0), 40.0)
        origins, directions = generate_rays(camera, 64, 48)
        hit = trace([teapot], origins, directions)
        assert 0.1 < hit.mask.mean() < 0.6
        assert hit.front_facing[hit.mask].all()
        assert (np.sum(hit.N * hit.Ng, -1)[hit.mask] > 0.0).all()
        # the body's widest point (radius 2 at height 0.9 in Newell's frame) seen side-on
        side = ray([teapot], (0.0, 0.9, 10.0), (0.0, 0.0, -1.0))
        assert side.t[()] == pytest.approx(8.0, abs=0.01)
        np.testing.assert_allclose(side.N, (0.0, 0.0, 1.0), atol=0.02)


class TestNearestHit:
    def test_nearest_of_overlapping_objects_in_any_order(self):
        objects = [
            Sphere((0.0, 0.0, 0.0), 1.0, material_id=0),
            Sphere((0.0, 0.0, 0.5), 1.0, material_id=1),
            Box((0.0, 0.0, -0.5), (1.0, 1.0, 3.0), material_id=2),
            Plane((0.0, 0.0, 0.8), (0.0, 0.0, 1.0), material_id=3),
            Plane((0.0, 0.0, 1.2), (0.0, 0.0, 1.0), size=(0.2, 0.2), material_id=4),
        ]
        origin, direction = (0.0, 0.0, 5.0), (0.0, 0.0, -1.0)
        for order in [objects, objects[::-1]]:
            hit = ray(order, origin, direction)
            assert hit.material_id[()] == 1
            assert hit.t[()] == 3.5
        # without sphere 1, the rectangle at z = 1.2 is nearest
        hit = ray([o for o in objects if o.material_id != 1], origin, direction)
        assert hit.material_id[()] == 4 and hit.t[()] == pytest.approx(3.8, abs=1e-12)
        # off the rectangle, the box top (z = 1.0) beats sphere 0 (z = 1.0 - ...)
        hit = ray([o for o in objects if o.material_id != 1], (0.3, 0.3, 5.0), direction)
        assert hit.material_id[()] == 2 and hit.t[()] == pytest.approx(4.0, abs=1e-12)

    def test_mesh_in_front_of_and_behind_sphere(self):
        sphere = Sphere((0.0, 0.0, 0.0), 1.0, material_id=0)
        near = triangle_mesh(material_id=1, transform=Transform(translate=(0.0, 0.0, 2.0)))
        far = triangle_mesh(material_id=2, transform=Transform(translate=(0.0, 0.0, -2.0)))
        hit = ray([sphere, near, far], (0.0, 0.0, 5.0), (0.0, 0.0, -1.0))
        assert hit.material_id[()] == 1 and hit.object_id[()] == 1 and hit.t[()] == 3.0
        hit = ray([sphere, far], (0.0, 0.0, 5.0), (0.0, 0.0, -1.0))
        assert hit.material_id[()] == 0 and hit.t[()] == 4.0

    def test_leading_shape_is_kept(self):
        origins = np.zeros((2, 3, 4, 3))
        origins[..., 2] = 5.0
        directions = np.zeros_like(origins)
        directions[..., 2] = -1.0
        directions[0, ..., 0] = 1.0  # these miss
        directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        hit = trace([Sphere((0.0, 0.0, 0.0), 1.0), Box((0.0, 0.0, -3.0), (1.0, 1.0, 1.0))], origins, directions)
        assert hit.shape == (2, 3, 4)
        np.testing.assert_allclose(hit.V, -directions, atol=1e-15)
        for name in ("P", "N", "Ng", "V"):
            assert getattr(hit, name).shape == (2, 3, 4, 3)
        for name in ("t", "material_id", "back_material_id", "object_id", "front_facing", "mask"):
            assert getattr(hit, name).shape == (2, 3, 4)
        assert hit.material_id.dtype == np.int32 and hit.mask.dtype == bool
        assert not hit.mask[0].any() and hit.mask[1].all()

    def test_camera_image_of_sphere(self):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
        origins, directions = generate_rays(camera, 33, 21, 2)
        tracer = Tracer([Sphere((0.0, 0.0, 0.0), 1.0), Plane((0.0, -1.0, 0.0), (0.0, 1.0, 0.0), material_id=1)])
        hit = tracer.trace(origins, directions)
        np.testing.assert_allclose(np.linalg.norm(hit.P[hit.material_id == 0], axis=-1), 1.0, atol=1e-14)
        np.testing.assert_allclose(hit.P[hit.material_id == 1][:, 1], -1.0, atol=1e-12)
        np.testing.assert_allclose(hit.P[hit.mask], (origins + hit.t[..., None] * directions)[hit.mask])
        assert hit.mask[-1].all() and not hit.mask[0].any()  # floor at the bottom, sky at the top
        centre = trace(tracer, np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, -1.0]))
        assert centre.t[()] == 4.0

    def test_empty_scene(self):
        hit = trace([], np.zeros((2, 3)), np.tile([0.0, 0.0, 1.0], (2, 1)))
        assert not hit.mask.any() and np.isinf(hit.t).all()
