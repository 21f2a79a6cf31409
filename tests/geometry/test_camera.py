"""Tests for phonglab.geometry.camera: frames, pixel rays, stratified samples, validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from phonglab.geometry.camera import (
    OrthographicCamera,
    PerspectiveCamera,
    exr_world_to_camera,
    exr_world_to_ndc,
    generate_rays,
    subpixel_offsets,
)


def camera_space(camera, directions):
    """Directions expressed in the camera frame (x right, y up, -z forward)."""
    return directions @ camera.world_from_camera[:3, :3]


class TestFrame:
    def test_world_from_camera_is_rigid_and_looks_at_target(self):
        camera = PerspectiveCamera((1.0, 2.0, 3.0), (4.0, -1.0, 0.5), (0.0, 1.0, 0.0), 50.0)
        matrix = camera.world_from_camera
        rotation = matrix[:3, :3]
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
        np.testing.assert_allclose(matrix[:3, 3], (1.0, 2.0, 3.0))
        np.testing.assert_allclose(matrix[3], (0.0, 0.0, 0.0, 1.0))
        forward = np.subtract((4.0, -1.0, 0.5), (1.0, 2.0, 3.0))
        forward /= np.linalg.norm(forward)
        np.testing.assert_allclose(camera.view_direction, forward, atol=1e-15)
        np.testing.assert_allclose(rotation @ (0.0, 0.0, -1.0), forward, atol=1e-12)
        # camera +y is the world up projected perpendicular to the view direction
        assert rotation[:, 1] @ (0.0, 1.0, 0.0) > 0.0
        assert abs(rotation[:, 1] @ forward) < 1e-12

    def test_default_frame_for_camera_on_positive_z(self):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
        np.testing.assert_allclose(camera.world_from_camera[:3, :3], np.eye(3), atol=1e-15)

    def test_frozen(self):
        camera = OrthographicCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 2.0)
        with pytest.raises(dataclasses.FrozenInstanceError):
            camera.height = 3.0


class TestPerspectiveRays:
    def test_shapes_dtype_and_unit_directions(self):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
        origins, directions = generate_rays(camera, 8, 6, 3)
        assert origins.shape == directions.shape == (6, 8, 9, 3)
        assert origins.dtype == directions.dtype == np.float64
        np.testing.assert_allclose(np.linalg.norm(directions, axis=-1), 1.0, atol=1e-15)
        np.testing.assert_array_equal(origins, np.broadcast_to((0.0, 0.0, 5.0), origins.shape))

    def test_centre_ray_points_at_look_at(self):
        position, look_at = (1.0, 2.0, 3.0), (-2.0, 0.5, -4.0)
        camera = PerspectiveCamera(position, look_at, (0.0, 1.0, 0.0), 70.0)
        _, directions = generate_rays(camera, 7, 5, 1)
        expected = np.subtract(look_at, position)
        expected /= np.linalg.norm(expected)
        np.testing.assert_allclose(directions[2, 3, 0], expected, atol=1e-14)

    def test_row_zero_is_top_and_column_zero_is_left(self):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
        _, directions = generate_rays(camera, 4, 4, 1)
        assert directions[0, 0, 0, 1] > 0.0 and directions[-1, 0, 0, 1] < 0.0
        assert directions[0, 0, 0, 0] < 0.0 and directions[0, -1, 0, 0] > 0.0

    @pytest.mark.parametrize(("width", "height", "fov"), [(16, 9, 60.0), (10, 20, 90.0), (5, 5, 30.0)])
    def test_image_edges_match_fov_and_aspect(self, width, height, fov):
        camera = PerspectiveCamera((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), fov)
        _, directions = generate_rays(camera, width, height, 1)
        local = camera_space(camera, directions[..., 0, :])
        plane = local[..., :2] / -local[..., 2:]  # image-plane coordinates at distance 1
        tan_half = math.tan(math.radians(fov) / 2.0)
        # pixel centres are half a pixel inside the edges; extrapolate to the edge
        top = plane[0, 0, 1] + (plane[0, 0, 1] - plane[1, 0, 1]) / 2.0
        right = plane[0, -1, 0] + (plane[0, -1, 0] - plane[0, -2, 0]) / 2.0
        assert top == pytest.approx(tan_half, rel=1e-12)
        assert right == pytest.approx(tan_half * width / height, rel=1e-12)

    def test_corner_ray_angle_with_axis(self):
        width, height, fov = 32, 18, 50.0
        camera = PerspectiveCamera((3.0, 1.0, -2.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), fov)
        _, directions = generate_rays(camera, width, height, 1)
        tan_half = math.tan(math.radians(fov) / 2.0)
        aspect = width / height
        # the top-left pixel centre sits at (-(aspect - 1/H), 1 - 1/H) in half-height units
        x = (aspect - 1.0 / height) * tan_half
        y = (1.0 - 1.0 / height) * tan_half
        expected = math.atan(math.hypot(x, y))
        cosine = directions[0, 0, 0] @ camera.view_direction
        assert math.acos(cosine) == pytest.approx(expected, rel=1e-10)
        # and the four corners are symmetric about the axis
        corners = directions[[0, 0, -1, -1], [0, -1, 0, -1], 0]
        np.testing.assert_allclose(corners @ camera.view_direction, cosine, rtol=1e-12)

    def test_stratified_rows_on_image_plane(self):
        # a one-pixel picture with a 90 degree fov spans y in [-1, 1] on the image plane
        camera = PerspectiveCamera((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), 90.0)
        _, directions = generate_rays(camera, 1, 1, 4)
        local = camera_space(camera, directions[0, 0])
        y = local[:, 1] / -local[:, 2]
        # sample rows at 1/8, 3/8, 5/8, 7/8 of the pixel: y = 1 - 2 * fraction
        np.testing.assert_allclose(np.unique(np.round(y, 12))[::-1], [0.75, 0.25, -0.25, -0.75])


class TestOrthographicRays:
    def test_parallel_and_spaced_by_height_over_rows(self):
        camera = OrthographicCamera((1.0, 2.0, 10.0), (1.0, 2.0, 0.0), (0.0, 1.0, 0.0), 3.0)
        origins, directions = generate_rays(camera, 6, 4, 1)
        np.testing.assert_array_equal(directions, np.broadcast_to((0.0, 0.0, -1.0), directions.shape))
        spacing = 3.0 / 4
        np.testing.assert_allclose(np.diff(origins[:, 0, 0, 1]), -spacing, rtol=1e-12)
        np.testing.assert_allclose(np.diff(origins[0, :, 0, 0]), spacing, rtol=1e-12)
        np.testing.assert_allclose(origins[..., 2], 10.0)
        # pixel centres span the view rectangle minus half a pixel on each side
        assert origins[0, 0, 0, 0] == pytest.approx(1.0 - 3.0 * 6 / 4 / 2 + spacing / 2)
        assert origins[0, 0, 0, 1] == pytest.approx(2.0 + 3.0 / 2 - spacing / 2)
        np.testing.assert_allclose(origins.reshape(-1, 3).mean(axis=0), (1.0, 2.0, 10.0))

    def test_oblique_view_direction(self):
        camera = OrthographicCamera((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 2.0)
        origins, directions = generate_rays(camera, 3, 3, 2)
        np.testing.assert_allclose(directions, np.broadcast_to(-np.ones(3) / math.sqrt(3.0), directions.shape))
        # all origins lie on the plane through position perpendicular to the view
        np.testing.assert_allclose((origins - 1.0) @ camera.view_direction, 0.0, atol=1e-14)


class TestStratifiedSamples:
    def test_single_sample_is_pixel_centre(self):
        np.testing.assert_array_equal(subpixel_offsets(1), [[0.5, 0.5]])

    def test_two_by_two_cell_centres(self):
        np.testing.assert_array_equal(
            subpixel_offsets(2), [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]
        )

    def test_n_by_n_grid_is_stratified(self):
        offsets = subpixel_offsets(5)
        assert offsets.shape == (25, 2)
        cells = np.floor(offsets * 5).astype(int)
        assert len({tuple(c) for c in cells}) == 25
        np.testing.assert_allclose(offsets * 5 - cells, 0.5)

    def test_ray_origins_follow_offsets(self):
        height = 4
        camera = OrthographicCamera((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), float(height))
        origins, _ = generate_rays(camera, 4, height, 3)  # one world unit per pixel
        top_left_corner = np.array([-2.0, 2.0])
        offsets = subpixel_offsets(3)
        expected = top_left_corner + offsets * (1.0, -1.0)
        np.testing.assert_allclose(origins[0, 0, :, :2], expected, atol=1e-14)
        np.testing.assert_allclose(origins[1, 2, :, :2], expected + (2.0, -1.0), atol=1e-14)

    def test_deterministic(self):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
        first = generate_rays(camera, 5, 3, 2)
        second = generate_rays(camera, 5, 3, 2)
        np.testing.assert_array_equal(first[1], second[1])


class TestValidation:
    @pytest.mark.parametrize(
        ("kwargs", "field"),
        [
            ({"position": (0.0, float("nan"), 0.0)}, "position"),
            ({"position": (0.0, 0.0)}, "position"),
            ({"look_at": (0.0, 0.0, float("inf"))}, "look_at"),
            ({"look_at": (0.0, 0.0, 5.0)}, "look_at"),
            ({"up": (0.0, 0.0, 3.0)}, "up"),
            ({"up": (0.0, 0.0, 0.0)}, "up"),
            ({"fov": 0.0}, "fov"),
            ({"fov": 180.0}, "fov"),
            ({"fov": -10.0}, "fov"),
            ({"fov": float("nan")}, "fov"),
        ],
    )
    def test_perspective(self, kwargs, field):
        arguments = {"position": (0.0, 0.0, 5.0), "look_at": (0.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0), "fov": 45.0}
        arguments.update(kwargs)
        with pytest.raises(ValueError, match=field):
            PerspectiveCamera(**arguments)

    @pytest.mark.parametrize("height", [0.0, -1.0, float("inf")])
    def test_orthographic_height(self, height):
        with pytest.raises(ValueError, match="height"):
            OrthographicCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), height)

    def test_error_names_value(self):
        with pytest.raises(ValueError, match="200"):
            PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 200)

    @pytest.mark.parametrize(
        ("width", "height", "samples", "field"),
        [(0, 4, 1, "width"), (4, -1, 1, "height"), (4, 4, 0, "samples"), (2.5, 4, 1, "width")],
    )
    def test_generate_rays_sizes(self, width, height, samples, field):
        camera = PerspectiveCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0)
        with pytest.raises(ValueError, match=field):
            generate_rays(camera, width, height, samples)


class TestExrMatrices:
    """OpenEXR's worldToCamera and worldToNDC (Imath row vectors) against the rays through each pixel."""

    CAMERAS = [
        PerspectiveCamera(position=(1.0, 2.0, 5.0), look_at=(0.0, 0.5, -1.0), up=(0.1, 1.0, 0.0), fov=55.0),
        OrthographicCamera(position=(-2.0, 1.0, 3.0), look_at=(1.0, 0.0, 0.0), height=2.5),
    ]

    @staticmethod
    def project(matrix, points):
        homogeneous = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1) @ matrix
        return homogeneous[..., :3] / homogeneous[..., 3:]

    @pytest.mark.parametrize("camera", CAMERAS, ids=["perspective", "orthographic"])
    @pytest.mark.parametrize("distance", [0.5, 7.0])
    def test_points_on_a_pixel_ray_land_on_the_pixel_centre(self, camera, distance):
        width, height = 7, 5
        origins, directions = generate_rays(camera, width, height)
        points = (origins + distance * directions)[:, :, 0]
        ndc = self.project(exr_world_to_ndc(camera, width, height), points)
        rows, columns = np.mgrid[0:height, 0:width]
        np.testing.assert_allclose(ndc[..., 0], (columns + 0.5) / width, atol=1e-12)
        np.testing.assert_allclose(ndc[..., 1], (rows + 0.5) / height, atol=1e-12)

    @pytest.mark.parametrize("camera", CAMERAS, ids=["perspective", "orthographic"])
    def test_camera_space_is_renderman_left_handed(self, camera):
        matrix = exr_world_to_camera(camera)
        np.testing.assert_allclose(self.project(matrix, np.array(camera.position)), 0.0, atol=1e-12)
        ahead = np.array(camera.position) + 3.0 * camera.view_direction
        np.testing.assert_allclose(self.project(matrix, ahead), [0.0, 0.0, 3.0], atol=1e-12)
        frame = camera.world_from_camera
        right, up = frame[:3, 0], frame[:3, 1]
        np.testing.assert_allclose(self.project(matrix, np.array(camera.position) + right), [1, 0, 0], atol=1e-12)
        np.testing.assert_allclose(self.project(matrix, np.array(camera.position) + up), [0, 1, 0], atol=1e-12)
        assert np.linalg.det(matrix[:3, :3]) == pytest.approx(-1.0)  # a mirror: left-handed from right-handed
