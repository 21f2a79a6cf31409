"""Tests for phonglab.geometry._embree and the frame path of phonglab.geometry.trace (Tracer.trace_band)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from phonglab.geometry import _embree
from phonglab.geometry.camera import OrthographicCamera, PerspectiveCamera, generate_rays
from phonglab.geometry.objects import Box, Mesh, Plane, Sphere, Transform
from phonglab.geometry.trace import BandHits, Tracer

RNG = np.random.default_rng(12)


def band_hits(rays: int, pixels: int) -> BandHits:
    """Empty output arrays for a band of ``rays`` rays over ``pixels`` pixels."""
    return BandHits(np.empty(rays, bool), np.empty(pixels, np.float32), np.empty((rays, 3), np.float32),
                    np.empty((rays, 3), np.float32), np.empty(rays, np.int32), np.empty(rays, bool))


def scene() -> list:
    """Triangles (a tilted box, a rectangle, a mesh), spheres (one an ellipsoid) and an infinite floor."""
    vertices = np.array([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 1.5, -0.5], [0.0, 0.2, 1.0]])
    return [
        Box((0.6, 0.3, 0.0), (0.8, 0.6, 0.5), transform=Transform(rotate=(10.0, 35.0, 0.0))),
        Plane((0.0, 0.0, -2.0), (0.0, 0.0, 1.0), size=(3.0, 2.0)),
        Mesh(vertices, np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]),
             transform=Transform(translate=(-1.2, -0.2, 0.3), scale=0.6)),
        Sphere((-0.4, 0.5, 0.4), 0.35),
        Sphere((0.0, 0.0, 0.0), 0.3, transform=Transform(translate=(1.1, -0.4, 0.8), scale=(1.5, 0.7, 1.0))),
        Plane((0.0, -0.6, 0.0), (0.0, 1.0, 0.0)),
    ]


def test_the_library_is_the_one_embreex_ships():
    path = _embree.library_path()
    assert path.parent.name == "embreex.libs" and path.name.startswith("libembree4")


class TestTriangleScene:
    def test_hits_are_the_triangles_plane_hits(self):
        """Random rays at one triangle: hit inside it (barycentric test in float64), missed outside."""
        corners = np.array([[-1.0, -1.0, 0.0], [1.5, -0.5, 0.2], [0.0, 1.0, -0.3]])
        tracer = Tracer([Mesh(corners, np.array([[0, 1, 2]]))])
        targets = RNG.uniform(-1.5, 1.5, size=(500, 3))
        targets[:, 2] = 0.0
        origins = targets + np.array([0.1, -0.2, 4.0])
        directions = targets - origins
        directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        hit = tracer.trace(origins, directions)
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        t = ((corners[0] - origins) @ normal) / (directions @ normal)
        points = origins + t[:, None] * directions
        # barycentric coordinates of each ray's point in the triangle's plane
        edges = np.stack([corners[1] - corners[0], corners[2] - corners[0]], axis=1)
        u, v = np.linalg.lstsq(edges, (points - corners[0]).T, rcond=None)[0]
        inside = (u > 1e-4) & (v > 1e-4) & (u + v < 1.0 - 1e-4)
        outside = (u < -1e-4) | (v < -1e-4) | (u + v > 1.0 + 1e-4)
        assert inside.sum() > 100 and outside.sum() > 100
        assert hit.mask[inside].all() and not hit.mask[outside].any()
        np.testing.assert_allclose(hit.t[inside], t[inside], rtol=1e-12)
        np.testing.assert_allclose(hit.P[inside], points[inside], atol=1e-12)

    def test_hits_behind_the_origin_are_missed(self):
        tracer = Tracer([Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), size=(2.0, 2.0))])
        hit = tracer.trace(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.1, 0.1, -1e-6]]),
                           np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
        np.testing.assert_array_equal(hit.mask, [True, False, False])
        assert hit.t[0] == 1.0

    def test_close_releases_and_tracing_after_raises(self):
        tracer = Tracer([Box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))])
        tracer.close()
        tracer.close()
        with pytest.raises(ValueError, match="closed"):
            tracer.trace(np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, -1.0]))
        scene = _embree.TriangleScene(np.eye(3), np.array([[0, 1, 2]]))
        assert scene.handle
        scene.close()
        assert scene.handle == 0
        scene.close()


@pytest.mark.parametrize("count", [1, 15, 16, 17, 33])
def test_packet_tails_trace_like_single_rays(count):
    """Any number of rays (16 a packet, the last one partial) gives each ray what it gets traced alone."""
    tracer = Tracer(scene())
    origins = RNG.uniform(-0.3, 0.3, size=(count, 3)) + np.array([0.0, 0.5, 5.0])
    directions = RNG.uniform(-0.4, 0.4, size=(count, 3)) + np.array([0.0, -0.1, -1.0])
    together = tracer.trace(origins, directions)
    alone = [tracer.trace(o, d) for o, d in zip(origins, directions, strict=True)]
    assert together.mask.any() and not together.mask.all() or count < 16
    for name in ("t", "P", "N", "Ng", "V", "object_id", "material_id", "front_facing", "mask"):
        np.testing.assert_array_equal(getattr(together, name), [getattr(hit, name) for hit in alone], err_msg=name)


@pytest.mark.parametrize("camera", [
    PerspectiveCamera((0.3, 1.2, 5.0), (0.0, 0.2, 0.0), (0.0, 1.0, 0.0), 50.0),
    OrthographicCamera((0.0, 0.4, 6.0), (0.0, 0.4, 0.0), (0.1, 1.0, 0.0), 4.0),
])
@pytest.mark.parametrize("objects", [scene(), [o for o in scene() if getattr(o, "size", None) is None]],
                         ids=["triangles", "no-triangles"])
def test_trace_band_is_the_gbuffer_of_the_camera_rays(camera, objects):
    """The frame path's compact float32 hits are the GBuffer's of generate_rays, rounded once; alpha the mean."""
    width, height, n, top, rows = 37, 23, 2, 5, 7  # 37 · 7 · 4 rays: not a multiple of 16
    tracer = Tracer(objects)
    origins, directions = generate_rays(camera, width, height, n)
    reference = tracer.trace(origins[top:top + rows], directions[top:top + rows])
    hits = band_hits(rows * width * n * n, rows * width)
    k = tracer.trace_band(camera, width, height, n, top, rows, hits)
    mask = reference.mask.reshape(-1)
    assert k == mask.sum() and 0 < k < mask.size
    np.testing.assert_array_equal(hits.mask, mask)
    np.testing.assert_array_equal(hits.alpha, reference.mask.mean(axis=2).reshape(-1).astype(np.float32))
    np.testing.assert_array_equal(hits.P[:k], reference.P[reference.mask].astype(np.float32))
    np.testing.assert_array_equal(hits.N[:k], reference.N[reference.mask].astype(np.float32))
    np.testing.assert_array_equal(hits.object_id[:k], reference.object_id[reference.mask])
    np.testing.assert_array_equal(hits.front_facing[:k], reference.front_facing[reference.mask])
    camera_gbuffer = tracer.trace_camera(camera, width, height, n, top, rows)
    for name in ("t", "P", "N", "Ng", "V", "object_id", "material_id", "back_material_id", "front_facing", "mask"):
        np.testing.assert_array_equal(getattr(camera_gbuffer, name), getattr(reference, name), err_msg=name)


def test_spheres_a_packet_cannot_reach_are_skipped_without_changing_a_hit():
    """Many small spheres and ellipsoids: the frame path (which skips spheres outside a packet's cone) hits
    exactly what the G-buffer of the same rays (tested against every sphere) hits."""
    rng = np.random.default_rng(3)
    spheres = [Sphere(tuple(rng.uniform(-2.0, 2.0, 3)), float(rng.uniform(0.01, 0.4)),
                      transform=Transform(rotate=tuple(rng.uniform(0.0, 90.0, 3)),
                                          scale=tuple(rng.uniform(0.3, 2.0, 3))))
               for _ in range(40)]
    camera = PerspectiveCamera((0.2, 0.5, 7.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0)
    width, height, n = 64, 48, 2
    tracer = Tracer(spheres)
    origins, directions = generate_rays(camera, width, height, n)
    reference = tracer.trace(origins, directions)
    hits = band_hits(width * height * n * n, width * height)
    k = tracer.trace_band(camera, width, height, n, 0, height, hits)
    assert 0.1 < k / reference.mask.size < 0.9
    np.testing.assert_array_equal(hits.mask, reference.mask.reshape(-1))
    np.testing.assert_array_equal(hits.P[:k], reference.P[reference.mask].astype(np.float32))
    np.testing.assert_array_equal(hits.object_id[:k], reference.object_id[reference.mask])


_CACHE_PROBE = """
import json, numpy as np
from phonglab.geometry.objects import Box, Sphere
from phonglab.geometry._kernel import trace_packets
from phonglab.geometry.trace import Tracer
Tracer([Box((0, 0, 0), (1, 1, 1)), Sphere((0, 2, 0), 0.5)]).trace(np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, -1.0]))
stats = trace_packets.stats
print(json.dumps({"hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values())}))
"""


def test_the_kernel_calling_embree_is_cached(tmp_path):
    """A second process loads the kernel (which calls rtcIntersect16) from numba's cache, compiling nothing."""
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    runs = [json.loads(subprocess.run([sys.executable, "-c", _CACHE_PROBE], capture_output=True, text=True,
                                      check=True, env=env, timeout=600).stdout) for _ in range(2)]
    assert runs == [{"hits": 0, "misses": 1}, {"hits": 1, "misses": 0}]
