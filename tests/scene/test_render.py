"""meshgrasp.scene.render and meshgrasp.scene.noise: depth against analytic depth,
segmentation ids, the point cloud against the depth image, the noise model, visible
contacts, and the ray engines agreeing."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from trimesh.ray.ray_triangle import RayMeshIntersector

from meshgrasp.mesh import surface
from meshgrasp.scene.camera import Camera, Intrinsics, look_at, project
from meshgrasp.scene.noise import DepthNoise, apply_depth_noise, depth_edges
from meshgrasp.scene.render import (
    BACKGROUND_ID,
    FIRST_OBJECT_ID,
    SUPPORT_ID,
    RenderScene,
    render_view,
    render_views,
    visible_contacts,
)

TABLE = (0.8, 0.6, 0.04)  # extents, metres; its top at z = 0
BOXES = [((0.06, 0.04, 0.10), (0.10, 0.05)), ((0.05, 0.05, 0.05), (-0.12, -0.04))]


def boxes() -> tuple[list[trimesh.Trimesh], list[np.ndarray]]:
    """The table and two boxes resting on it, each in its own frame, and their poses."""
    meshes = [trimesh.creation.box(extents=TABLE)]
    poses = [np.eye(4)]
    poses[0][2, 3] = -TABLE[2] / 2
    for extents, (x, y) in BOXES:
        meshes.append(trimesh.creation.box(extents=extents))
        pose = np.eye(4)
        pose[:3, 3] = (x, y, extents[2] / 2)
        poses.append(pose)
    return meshes, poses


@pytest.fixture(scope="module")
def scene() -> RenderScene:
    meshes, poses = boxes()
    return RenderScene(meshes, [SUPPORT_ID, FIRST_OBJECT_ID, FIRST_OBJECT_ID + 1], poses)


@pytest.fixture(scope="module")
def tilted() -> Camera:
    """The default RealSense camera at half its resolution (320 x 240: a quarter of the
    rays), its focal lengths still unequal and its principal point off centre."""
    k = Intrinsics()
    half = Intrinsics(k.width // 2, k.height // 2, k.fx / 2, k.fy / 2, (k.cx - 0.5) / 2,
                      (k.cy - 0.5) / 2)
    return Camera(look_at([0.45, -0.55, 0.6], [0.0, 0.0, 0.0]), half)


@pytest.fixture(scope="module")
def view(scene, tilted):
    return render_view(scene, tilted)


@pytest.fixture(scope="module")
def thumbnail(tilted) -> Camera:
    """The tilted camera at 80 x 60 pixels: enough for what the noise's seeding does."""
    return Camera(tilted.pose, Intrinsics.from_fov(80, 60, 42.5))


def plane_depth(camera: Camera, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Analytic z-depth ``(h, w)`` of the plane ``z = height`` through every pixel centre
    and the world point each pixel's ray meets it at ``(h, w, 3)``."""
    k = camera.intrinsics
    u, v = np.meshgrid(np.arange(k.width), np.arange(k.height))
    d = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(u.shape)], axis=-1)
    dw = d @ camera.pose[:3, :3].T
    s = (height - camera.pose[2, 3]) / dw[..., 2]  # z = 1 rays: s is the z-depth
    return s, camera.pose[:3, 3] + s[..., None] * dw


# ---------------------------------------------------------------------------- depth
def test_depth_of_a_box_face_seen_head_on_is_its_distance():
    box = trimesh.creation.box(extents=(0.3, 0.3, 0.3))
    # the default RealSense intrinsics: no pixel's ray meets a face diagonal exactly, which
    # Embree 2 (the embreex floor) may let through to the far face (docs/dependencies.md)
    camera = Camera(look_at([0.0, 0.0, 0.85], [0.0, 0.0, 0.0], up=[0.0, 1.0, 0.0]))
    view = render_view(RenderScene([box], [FIRST_OBJECT_ID]), camera)
    seen = view.segmentation == FIRST_OBJECT_ID
    assert seen.sum() > 10_000
    np.testing.assert_allclose(view.depth[seen], 0.85 - 0.15, atol=1e-6, rtol=0)
    assert (view.depth[~seen] == 0).all()


def test_depth_of_the_tilted_table_top_is_the_analytic_depth(view, tilted):
    expected, hit = plane_depth(tilted, 0.0)
    # pixels whose ray meets the top inside its rectangle and that see the table (not a
    # box in front of it) see the top
    inside = ((np.abs(hit[..., 0]) < TABLE[0] / 2 - 1e-5)
              & (np.abs(hit[..., 1]) < TABLE[1] / 2 - 1e-5))
    on_top = inside & (view.segmentation == SUPPORT_ID)
    assert on_top.sum() > 25_000  # of 76,800 pixels
    np.testing.assert_allclose(view.depth[on_top], expected[on_top], atol=1e-6, rtol=0)


def test_depth_of_a_box_top_is_the_analytic_depth(view, tilted):
    extents, (x, y) = BOXES[0]
    expected, hit = plane_depth(tilted, extents[2])
    # pixels whose ray meets the top plane inside the box's top (10 um in from its edges,
    # where float32 embree may pick a side face) see the top
    inside = ((np.abs(hit[..., 0] - x) < extents[0] / 2 - 1e-5)
              & (np.abs(hit[..., 1] - y) < extents[1] / 2 - 1e-5))
    on_top = inside & (view.segmentation == FIRST_OBJECT_ID)
    assert (on_top == inside).all()  # nothing is in front of it
    assert on_top.sum() > 125
    np.testing.assert_allclose(view.depth[on_top], expected[on_top], atol=1e-6, rtol=0)


# ---------------------------------------------------------------------------- ids
def test_segmentation_ids_are_the_meshes_each_pixel_sees(view):
    meshes, poses = boxes()
    points = view.world_points()
    ids = view.point_ids()
    assert set(np.unique(view.segmentation)) == {BACKGROUND_ID, SUPPORT_ID, FIRST_OBJECT_ID,
                                                 FIRST_OBJECT_ID + 1}
    for index, (mesh, pose) in enumerate(zip(meshes, poses, strict=True)):
        lo, hi = mesh.bounds + pose[:3, 3]
        mine = points[ids == [SUPPORT_ID, FIRST_OBJECT_ID, FIRST_OBJECT_ID + 1][index]]
        assert len(mine) > 125
        assert ((mine >= lo - 1e-6) & (mine <= hi + 1e-6)).all()
    assert (view.depth[view.segmentation == BACKGROUND_ID] == 0).all()


def test_the_pixel_at_a_box_top_centre_sees_that_box(view, tilted):
    for i, (extents, (x, y)) in enumerate(BOXES):
        local = (np.array([x, y, extents[2]]) - tilted.pose[:3, 3]) @ tilted.pose[:3, :3]
        u, v = np.rint(project(local, tilted.intrinsics)).astype(int)
        assert view.segmentation[v, u] == FIRST_OBJECT_ID + i


def test_scene_ids_must_be_positive_16_bit_integers():
    box = trimesh.creation.box()
    with pytest.raises(ValueError, match=r"ids\[0\] must be an integer in \[1, 65535\]"):
        RenderScene([box], [0])
    with pytest.raises(ValueError, match="one id per mesh"):
        RenderScene([box, box], [2])


# ---------------------------------------------------------------------------- points
def test_the_point_cloud_back_projects_to_the_depth_image(view):
    points = view.points()
    k = view.camera.intrinsics
    pixels = np.flatnonzero(view.depth.reshape(-1) > 0)
    assert points.shape == (len(pixels), 3) and points.dtype == np.float32
    uv = project(points, k)
    np.testing.assert_allclose(uv[:, 0], pixels % k.width, atol=2e-3)
    np.testing.assert_allclose(uv[:, 1], pixels // k.width, atol=2e-3)
    np.testing.assert_array_equal(points[:, 2], view.depth.reshape(-1)[pixels])


def test_world_points_lie_on_the_surfaces_seen(view, tilted):
    _, hit = plane_depth(tilted, 0.0)
    inside = ((np.abs(hit[..., 0]) < TABLE[0] / 2 - 1e-5)
              & (np.abs(hit[..., 1]) < TABLE[1] / 2 - 1e-5))
    on_top = (inside & (view.segmentation == SUPPORT_ID)).reshape(-1)
    world = np.zeros((view.depth.size, 3))
    world[view.depth.reshape(-1) > 0] = view.world_points()
    np.testing.assert_allclose(world[on_top], hit.reshape(-1, 3)[on_top], atol=2e-6)


# ---------------------------------------------------------------------------- noise
def test_noise_is_off_by_default(view, scene, thumbnail):
    assert view.noise is None
    clean = render_view(scene, thumbnail)
    again = render_view(scene, thumbnail, rng=5)
    assert again.noise is None and (clean.depth > 0).sum() > 1000
    np.testing.assert_array_equal(again.depth, clean.depth)


def test_noise_is_seeded_and_its_parameters_recorded(scene, thumbnail):
    noise = DepthNoise(sigma=0.002, edge_dropout=0.3)
    a, b, c = (render_view(scene, thumbnail, noise=noise, rng=seed) for seed in (1, 1, 2))
    np.testing.assert_array_equal(a.depth, b.depth)
    assert not np.array_equal(a.depth, c.depth)
    assert a.noise == {"sigma": 0.002, "sigma_quadratic": 0.0, "edge_threshold": 0.01,
                       "edge_dropout": 0.3}


def test_render_views_draw_every_views_noise_from_one_seed(scene, thumbnail):
    cams = [thumbnail, Camera(look_at([-0.5, 0.4, 0.7], [0.0, 0.0, 0.0]),
                              thumbnail.intrinsics)]
    first = render_views(scene, cams, noise=DepthNoise(), rng=7)
    second = render_views(scene, cams, noise=DepthNoise(), rng=7)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.depth, b.depth)


def test_noise_drops_only_edge_pixels_and_adds_gaussian_error_of_sigma(view):
    noise = DepthNoise(sigma=0.003, edge_dropout=0.5)
    clean = view.depth
    noisy = apply_depth_noise(clean, noise, rng=0)
    edges = depth_edges(clean, noise.edge_threshold)
    lost = (clean > 0) & (noisy == 0)
    assert lost.any() and (lost <= edges).all()
    assert 0.35 < lost.sum() / edges.sum() < 0.65
    interior = (clean > 0) & ~edges
    error = (noisy - clean)[interior].astype(np.float64)
    assert abs(error.mean()) < 1e-4
    assert error.std() == pytest.approx(0.003, rel=0.02)


def test_depth_edges_are_silhouettes_and_depth_steps():
    depth = np.zeros((5, 6))
    depth[1:4, 1:3] = 1.0
    depth[1:4, 3:5] = 0.9
    edges = depth_edges(depth, 0.05)
    assert not edges[2, 0] and not edges[0, 2]  # nothing seen there
    assert edges[2, 1] and edges[2, 2] and edges[2, 3]  # silhouette, step, step
    assert not depth_edges(depth, 0.5)[2, 2]  # a 10 cm step under a 50 cm threshold


@pytest.mark.parametrize("kwargs, match", [
    ({"sigma": -0.001}, "sigma must be finite and >= 0"),
    ({"edge_dropout": 1.5}, r"edge_dropout must be a probability in \[0, 1\]"),
    ({"edge_threshold": 0.0}, "edge_threshold must be finite and > 0"),
])
def test_bad_noise_parameters_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DepthNoise(**kwargs)


# ---------------------------------------------------------------------------- contacts
def test_visible_contacts_see_the_near_face_and_not_the_far_or_hidden_ones(view):
    (extents, (x, y)), _ = BOXES
    top = [x, y, extents[2]]
    bottom = [x, y, 0.0]  # on the table under the box: hidden by it
    beside = [x + 0.2, y - 0.1, 0.0]  # on the open table
    outside = [5.0, 0.0, 0.0]  # out of the image
    visible = visible_contacts([[top, bottom], [beside, outside]], view)
    assert visible.tolist() == [[True, False], [True, False]]
    assert visible_contacts([[top, beside]], view, ids=[FIRST_OBJECT_ID]).tolist() == [
        [True, False]]


def test_visible_contacts_refuse_ids_of_another_shape(view):
    with pytest.raises(ValueError, match=r"ids must be \(1,\) integers"):
        visible_contacts(np.zeros((1, 2, 3)), view, ids=[1, 2])


# ---------------------------------------------------------------------------- engines
@pytest.mark.parametrize("engine", ["ray_triangle", "pyemblite"])
def test_every_ray_engine_renders_the_same_view(monkeypatch, engine):
    """trimesh's numpy engine and pyemblite (where embreex is missing) render what
    embreex does."""
    if engine == "pyemblite":
        pytest.importorskip("pyemblite")
    meshes, poses = boxes()
    ids = [SUPPORT_ID, FIRST_OBJECT_ID, FIRST_OBJECT_ID + 1]
    small = Intrinsics.from_fov(40, 30, 45.0)
    camera = Camera(look_at([0.45, -0.55, 0.6], [0.0, 0.0, 0.0]), small)
    fast = render_view(RenderScene(meshes, ids, poses), camera)
    slow_scene = RenderScene(meshes, ids, poses)
    slow_scene.mesh.ray = RayMeshIntersector(slow_scene.mesh)
    monkeypatch.setattr(surface, "USE_PYEMBLITE", engine == "pyemblite")
    assert surface.ray_engine_name(slow_scene.mesh) == engine
    slow = render_view(slow_scene, camera)
    np.testing.assert_array_equal(slow.segmentation, fast.segmentation)
    np.testing.assert_allclose(slow.depth, fast.depth, atol=1e-7, rtol=0)


@pytest.mark.parametrize("bad", [0.5, -1, "seed", True])
def test_every_random_scene_function_refuses_a_seed_numpy_cannot_take_by_name(
        bad, scene, thumbnail):
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.scene.camera import hemisphere_cameras
    from meshgrasp.scene.layout import SceneObject, arrange_scene, place_objects

    box = SceneObject.prepare("box", load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1))))
    calls = [lambda: hemisphere_cameras(2, rng=bad),
             lambda: place_objects([box], rng=bad),
             lambda: arrange_scene([box], 1, rng=bad),
             lambda: apply_depth_noise(np.ones((4, 4)), DepthNoise(), rng=bad),
             lambda: render_views(scene, [thumbnail], noise=DepthNoise(), rng=bad)]
    for call in calls:
        with pytest.raises(ValueError, match="^rng must be None, an int seed"):
            call()
