"""Fuzz: generated degenerate meshes through load_object and the samplers.

Every case either loads and samples with finite outputs and unit normals, or raises a
ValueError with a message; never another exception type, never a warning (warnings are
errors in the test suite), never a process abort. Cases are built from a few base shapes
and the damage real files carry (duplicate faces and vertices, zero-area faces, flipped
windings, disconnected pieces, open shells, tiny and huge scales, NaN/inf vertices,
out-of-range indices, overlapping copies), each named case once and then seeded random
combinations, so a failure names its case and is reproduced by its id.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps, sample_contacts

# --- base shapes: (vertices (n, 3) float64 metres, faces (f, 3) int64) -------------------


def _arrays(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    return np.array(mesh.vertices, dtype=np.float64), np.array(mesh.faces, dtype=np.int64)


def _box(rng):
    return _arrays(trimesh.creation.box(rng.uniform(0.01, 0.08, 3)))


def _sphere(rng):
    return _arrays(trimesh.creation.icosphere(1, radius=rng.uniform(0.01, 0.04)))


def _l_shape(rng):
    a = trimesh.creation.box((0.06, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.06, 0.02))
    b.apply_translation((0.02, 0.02, 0.0))
    return _arrays(trimesh.util.concatenate([a, b]))


def _triangle(rng):
    return rng.uniform(-0.03, 0.03, (3, 3)), np.array([[0, 1, 2]])


def _flat_square(rng):
    v = np.array([[0.0, 0, 0], [0.05, 0, 0], [0.05, 0.05, 0], [0, 0.05, 0]])
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def _collinear(rng):
    t = np.sort(rng.uniform(0.0, 0.05, 5))
    v = np.outer(t, rng.normal(size=3))
    return v, np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])


def _soup(rng):
    """Random triangles: an open, self-intersecting, non-manifold mess."""
    v = rng.uniform(-0.03, 0.03, (30, 3))
    return v, rng.integers(0, 30, (10, 3))


BASES = {"box": _box, "sphere": _sphere, "l_shape": _l_shape, "triangle": _triangle,
         "flat_square": _flat_square, "collinear": _collinear, "soup": _soup}


# --- damage: (vertices, faces, rng) -> (vertices, faces) ----------------------------------

def _duplicate_faces(v, f, rng):
    pick = rng.choice(len(f), size=max(1, len(f) // 3))
    extra = f[pick].copy()
    flip = rng.random(len(extra)) < 0.5
    extra[flip] = extra[flip][:, ::-1]
    return v, np.vstack([f, extra])


def _duplicate_vertices(v, f, rng):
    """Every face its own corners (as STL stores them); bad indices stay bad."""
    bad = (f < 0) | (f >= len(v))
    out = v[np.where(bad, 0, f)].reshape(-1, 3)
    return out, np.where(bad, 3 * len(f) + 7, np.arange(3 * len(f)).reshape(-1, 3))


def _extent(v):
    finite = v[np.isfinite(v).all(axis=1)]
    return float(np.ptp(finite, axis=0).max()) if len(finite) else 0.05


def _zero_area_faces(v, f, rng):
    a, b = rng.choice(len(v), 2)
    mid = len(v)
    v = np.vstack([v, 0.5 * (v[a] + v[b])])
    return v, np.vstack([f, [[a, a, b], [a, b, mid], [b, b, b]]])


def _flip_windings(v, f, rng):
    f = f.copy()
    flip = rng.random(len(f)) < 0.4
    f[flip] = f[flip][:, ::-1]
    return v, f


def _disconnected_piece(v, f, rng):
    extent = _extent(v)
    return v_f_concat((v, f), (v + [3.0 * extent + 0.01, 0.0, 0.0], f))


def _overlapping_copy(v, f, rng):
    extent = _extent(v)
    return v_f_concat((v, f), (v + rng.uniform(-0.3, 0.3, 3) * extent, f))


def _exact_copy(v, f, rng):
    return v_f_concat((v, f), (v.copy(), f))


def _open_shell(v, f, rng):
    keep = rng.random(len(f)) > 0.2
    keep[0] = True
    return v, f[keep]


def _tiny(v, f, rng):
    return v * 10.0 ** rng.uniform(-7, -4), f


def _huge(v, f, rng):
    return v * 10.0 ** rng.uniform(3, 12), f


def _far_from_origin(v, f, rng):
    return v + rng.uniform(-1, 1, 3) * 10.0 ** rng.uniform(2, 5), f


def _nan_vertex(v, f, rng):
    v = v.copy()
    v[rng.integers(len(v)), rng.integers(3)] = rng.choice([np.nan, np.inf, -np.inf])
    return v, f


def _unused_nan_vertex(v, f, rng):
    return np.vstack([v, [[np.nan, np.inf, 0.0]]]), f


def _index_out_of_range(v, f, rng):
    f = f.copy()
    f[rng.integers(len(f)), rng.integers(3)] = rng.choice([-1, len(v), len(v) + 100])
    return v, f


def _jitter(v, f, rng):
    extent = _extent(v)
    return v + rng.normal(scale=1e-7 * extent, size=v.shape), f


def v_f_concat(*meshes):
    offsets = np.cumsum([0] + [len(v) for v, _ in meshes[:-1]])
    return (np.vstack([v for v, _ in meshes]),
            np.vstack([f + o for (_, f), o in zip(meshes, offsets, strict=True)]))


DAMAGE = {"duplicate_faces": _duplicate_faces, "duplicate_vertices": _duplicate_vertices,
          "zero_area_faces": _zero_area_faces, "flip_windings": _flip_windings,
          "disconnected_piece": _disconnected_piece, "overlapping_copy": _overlapping_copy,
          "exact_copy": _exact_copy, "open_shell": _open_shell, "tiny": _tiny, "huge": _huge,
          "far_from_origin": _far_from_origin, "nan_vertex": _nan_vertex,
          "unused_nan_vertex": _unused_nan_vertex,
          "index_out_of_range": _index_out_of_range, "jitter": _jitter}


def _cases() -> list[tuple[str, int, tuple[str, ...]]]:
    """(base, seed, damage) for each base alone, each damage alone on a box and on a
    sphere, then seeded random combinations of one to three kinds of damage."""
    cases = [(base, 0, ()) for base in BASES]
    cases += [(base, 1, (d,)) for d in DAMAGE for base in ("box", "sphere")]
    rng = np.random.default_rng(20240608)
    names, damage = list(BASES), list(DAMAGE)
    for seed in range(40):
        k = int(rng.integers(1, 4))
        cases.append((names[rng.integers(len(names))], 100 + seed,
                      tuple(damage[i] for i in rng.choice(len(damage), k, replace=False))))
    return cases


CASES = _cases()


def _build(base: str, seed: int, damage: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    v, f = BASES[base](rng)
    for name in damage:
        v, f = DAMAGE[name](v, f, rng)
    return v, f


def _check_loaded(obj, seed: int) -> None:
    mesh = obj.mesh
    assert len(mesh.faces) > 0 and np.isfinite(mesh.vertices).all()
    assert np.isfinite(obj.center_of_mass).all()
    assert np.isfinite(obj.characteristic_length) and obj.characteristic_length > 0
    lo, hi = mesh.bounds
    slack = 1e-9 * float(np.ptp(mesh.vertices, axis=0).max())
    assert np.all(obj.center_of_mass >= lo - slack) and np.all(obj.center_of_mass <= hi + slack)
    if obj.watertight:
        assert mesh.is_watertight and mesh.volume > 0
    points, normals = sample_contacts(obj, 64, rng=seed)
    assert np.isfinite(points).all()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-9)
    grasps = sample_antipodal_grasps(obj, ParallelJawGripper(), 3, rng=seed, max_samples=256,
                                     approach_angles=4)
    for name in ("poses", "widths", "contacts", "normals", "epsilon"):
        assert np.isfinite(getattr(grasps, name)).all(), name
    if len(grasps):
        np.testing.assert_allclose(np.linalg.norm(grasps.normals, axis=2), 1.0, rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize(("base", "seed", "damage"), CASES,
                         ids=[f"{b}-{s}-{'+'.join(d) or 'clean'}" for b, s, d in CASES])
def test_degenerate_mesh_loads_and_samples_or_raises_a_clear_value_error(base, seed, damage):
    vertices, faces = _build(base, seed, damage)
    source = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    try:
        obj = load_object(source)
    except ValueError as exc:
        assert len(str(exc)) > 10  # a message, not a bare exception
        return
    _check_loaded(obj, seed)
    # loading the loaded mesh again changes nothing that matters
    again = load_object(obj.mesh)
    assert again.watertight == obj.watertight
    if obj.watertight:
        assert again.mesh.volume == pytest.approx(obj.mesh.volume, rel=1e-6)
        np.testing.assert_allclose(again.center_of_mass, obj.center_of_mass,
                                   atol=1e-6 * obj.characteristic_length)


@pytest.mark.slow
@pytest.mark.parametrize("ext", ["obj", "stl", "ply", "off"])
def test_degenerate_mesh_files_load_or_raise_a_clear_value_error(tmp_path, ext):
    """The same contract through the file readers: each format stores the damage its own
    way (STL unmerges every vertex, OBJ and OFF keep NaN as text)."""
    for base, seed, damage in CASES[::7]:
        vertices, faces = _build(base, seed, damage)
        if not (faces.min() >= 0 and faces.max() < len(vertices)):
            continue  # trimesh cannot even write these; the in-memory test covers them
        path = tmp_path / f"{base}-{seed}.{ext}"
        trimesh.Trimesh(vertices, faces, process=False, validate=False).export(path)
        try:
            obj = load_object(path)
        except ValueError as exc:
            assert str(path) in str(exc) or len(str(exc)) > 10
            continue
        _check_loaded(obj, seed)


# A few closed ones: CoACD's remeshing takes 20 s on an open shell or the random soup.
DECOMPOSE_CASES = [("box", 1, ("duplicate_faces",)), ("sphere", 1, ("flip_windings",)),
                   ("box", 1, ("disconnected_piece",)), ("sphere", 1, ("overlapping_copy",)),
                   ("l_shape", 0, ("jitter",)), ("sphere", 1, ("tiny",))]


@pytest.mark.slow
@pytest.mark.parametrize(("base", "seed", "damage"), DECOMPOSE_CASES,
                         ids=[f"{b}-{s}-{'+'.join(d) or 'clean'}"
                              for b, s, d in DECOMPOSE_CASES])
def test_degenerate_mesh_decomposes_or_raises_a_clear_value_error(base, seed, damage):
    """CoACD runs in a child process: whatever it does with the mesh, this process lives
    and the answer is parts or a ValueError (DecompositionError) with a message."""
    fast = {"resolution": 100, "mcts_iterations": 10, "mcts_nodes": 3,
            "preprocess_resolution": 15, "mcts_max_depth": 1, "max_convex_hull": 4}
    vertices, faces = _build(base, seed, damage)
    try:
        obj = load_object(trimesh.Trimesh(vertices, faces, process=False, validate=False),
                          decompose=True, cache_dir=False, decompose_options=fast)
    except ValueError as exc:
        assert len(str(exc)) > 10
        return
    assert 1 <= len(obj.parts) <= 4
    for part in obj.parts:
        assert len(part.faces) > 0 and np.isfinite(part.vertices).all()
