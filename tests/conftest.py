"""Shared test set-up: the Hypothesis profile and the fixtures several test files use.

Hypothesis keeps no example database (nothing is written into the checkout) and has no
per-example deadline (the machines running the suite are shared and their timings vary).
``pytest -m "not slow"`` is the quick run; the ``slow`` tests are the end-to-end ones
(process pools, subprocesses, a Dask cluster, MuJoCo, large parameter sweeps) and the
property tests whose draws each cost a hull or an LP, most beside a quick sibling.
"""

from __future__ import annotations

import pathlib
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:  # the fixtures import the library: the xdist controller never needs it
    from meshgrasp.mesh.objects import GraspObject


#: Set to "1" in each xdist worker: dataset.executors.THREAD_VARS (a test keeps them equal;
#: importing the library here would load NumPy before they are set).
WORKER_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@pytest.hookimpl(tryfirst=True)  # before Hypothesis' plugin: --hypothesis-profile wins
def pytest_configure(config):
    """Load the Hypothesis profile where tests run: the process of a plain run, or each
    pytest-xdist worker; the xdist controller runs none and so never imports Hypothesis
    (with no bytecode cache, importing and assertion-rewriting it costs seconds), unless
    ``--hypothesis-profile`` asks it to load a profile there too."""
    controller = getattr(config.option, "numprocesses", None) and not hasattr(
        config, "workerinput")
    if controller and not getattr(config.option, "hypothesis_profile", None):
        return
    import os
    import signal

    if hasattr(config, "workerinput"):
        # One BLAS/OpenMP thread per xdist worker (set before NumPy loads OpenBLAS), as the
        # library's own pool gives its workers (dataset.executors.THREAD_VARS): `-n 2` on two
        # cores with OpenBLAS' two threads each oversubscribes them, and a small LAPACK
        # call then spins for ~0.1 s instead of 0.3 ms. A variable the user set is kept.
        for var in WORKER_THREAD_VARS:
            os.environ.setdefault(var, "1")
    # A suite started in the background of a non-interactive shell (`pytest &`, nohup)
    # inherits SIGINT ignored, and so would every command the tests start and then stop
    # with Ctrl-C: give the run Python's own SIGINT handler, so its children start with
    # the default disposition, as they do from a terminal.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    from hypothesis import settings

    settings.register_profile("meshgrasp", database=None, deadline=None)
    settings.load_profile("meshgrasp")


ASSETS = pathlib.Path(__file__).resolve().parents[1] / "assets"


@pytest.fixture(scope="session")
def mug() -> GraspObject:
    """``assets/mug.obj``: a non-convex mug with a handle."""
    from meshgrasp.mesh.objects import load_object

    return load_object(ASSETS / "mug.obj")


@pytest.fixture(scope="session")
def box_file(tmp_path_factory) -> pathlib.Path:
    """A 5 x 4 x 10 cm box (``trimesh.creation.box``) written as an OBJ file."""
    import trimesh

    path = tmp_path_factory.mktemp("meshes") / "box.obj"
    trimesh.creation.box(extents=[0.05, 0.04, 0.1]).export(path)
    return path


@pytest.fixture
def no_sampling(monkeypatch):
    """Sampling fails the test: a command's refusal of its outputs must come first."""
    import meshgrasp.sampling.antipodal

    def refuse(*args, **kwargs):
        raise AssertionError("sampled before checking the outputs")

    monkeypatch.setattr(meshgrasp.sampling.antipodal, "sample_antipodal_grasps", refuse)


@pytest.fixture(scope="session")
def bundled_objects() -> dict[str, GraspObject]:
    """Every bundled object (``assets/*.obj``), by file stem."""
    from meshgrasp.mesh.objects import load_object

    return {p.stem: load_object(p) for p in sorted(ASSETS.glob("*.obj"))}


@pytest.fixture(scope="session")
def blobs() -> dict[str, GraspObject]:
    """Three objects like PyBullet's ``random_urdfs`` (a few overlapping random convex
    lumps, 3 to 8 cm across, as one mesh of several bodies), seeded."""
    import numpy as np
    import trimesh

    from meshgrasp.mesh.objects import load_object

    rng = np.random.default_rng(7)
    out = {}
    for i in range(3):
        lumps = []
        for _ in range(int(rng.integers(2, 5))):
            points = rng.normal(size=(12, 3)) * rng.uniform(0.008, 0.015, size=3)
            lump = trimesh.convex.convex_hull(points + rng.normal(scale=0.008, size=3))
            lumps.append(lump)
        out[f"blob{i}"] = load_object(trimesh.util.concatenate(lumps))
    return out


@pytest.fixture(scope="session")
def scene_objects(bundled_objects, blobs):
    """The bundled objects that rest (all but the sphere; the torus left out for time)
    and the blobs, ready to place (``meshgrasp.scene.layout.SceneObject``), by key."""
    from meshgrasp.scene.layout import SceneObject

    chosen = {k: o for k, o in bundled_objects.items() if k not in ("sphere", "torus")}
    return {k: SceneObject.prepare(k, o) for k, o in {**chosen, **blobs}.items()}


def _write_pybullet_urdf(folder: pathlib.Path, stem: str, asset: str, *, scale: float = 0.015,
                        mass: float = 0.1, inertia: str = 'ixx="1" ixy="0" ixz="0" iyy="1" '
                        'iyz="0" izz="0"', inertial_origin: str = 'xyz="0 0 0" rpy="0 0 0"'
                        ) -> pathlib.Path:
    """``folder/STEM/STEM.urdf`` and its mesh ``STEM.obj`` in PyBullet's random_urdfs
    layout: the bundled ``asset`` divided by ``scale``, so that the URDF's mesh scale brings
    it back to its size in metres; by default PyBullet's mass (0.1 kg) and its impossible
    inertia (``ixx = iyy = 1, izz = 0``)."""
    import trimesh

    (folder / stem).mkdir(parents=True, exist_ok=True)
    mesh = trimesh.load(ASSETS / asset, process=False)
    trimesh.Trimesh(mesh.vertices / scale, mesh.faces, process=False).export(
        folder / stem / f"{stem}.obj")
    geometry = f'<geometry><mesh filename="{stem}.obj" scale="{scale} {scale} {scale}"/></geometry>'
    path = folder / stem / f"{stem}.urdf"
    path.write_text(f"""<?xml version="0.0" ?>
<robot name="blob{stem}">
  <link name="random_obj_{stem}">
    <inertial>
      <origin {inertial_origin}/>
      <mass value="{mass}"/>
      <inertia {inertia}/>
    </inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/>{geometry}</visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/>{geometry}</collision>
  </link>
</robot>
""")
    return path


@pytest.fixture(scope="session")
def pybullet_urdf_writer():
    """The writer of one object in PyBullet's layout, ``writer(folder, stem, asset, *,
    scale=0.015, mass=0.1, inertia=..., inertial_origin=...) -> folder/STEM/STEM.urdf``
    (see :func:`_write_pybullet_urdf`), for tests that build folders of their own."""
    return _write_pybullet_urdf


@pytest.fixture(scope="session")
def pybullet_urdfs(tmp_path_factory) -> pathlib.Path:
    """A folder in PyBullet's ``random_urdfs/NNN/NNN.urdf`` layout: ``000`` is
    ``assets/box.obj`` with PyBullet's impossible inertia, ``001`` is
    ``assets/l_bracket.obj`` at 0.3 kg with a possible inertia that is not the mesh's at
    uniform density (1.2 times it: mass nearer the rim), stated in its principal axes
    (``<inertial><origin rpy>``), and its centre of mass 2 mm from the volume centroid
    along +x."""
    import numpy as np
    import trimesh
    from scipy.spatial.transform import Rotation

    folder = tmp_path_factory.mktemp("random_urdfs")
    _write_pybullet_urdf(folder, "000", "box.obj")
    bracket = trimesh.load(ASSETS / "l_bracket.obj")
    moments, rotation = np.linalg.eigh(1.2 * bracket.moment_inertia * 0.3 / bracket.volume)
    if np.linalg.det(rotation) < 0:
        rotation[:, 2] *= -1
    rpy = Rotation.from_matrix(rotation).as_euler("xyz")  # URDF's fixed-axis roll, pitch, yaw

    def numbers(values) -> str:
        return " ".join(repr(float(v)) for v in values)

    i = [repr(float(m)) for m in moments]
    _write_pybullet_urdf(
        folder, "001", "l_bracket.obj", mass=0.3,
        inertia=f'ixx="{i[0]}" ixy="0" ixz="0" iyy="{i[1]}" iyz="0" izz="{i[2]}"',
        inertial_origin=f'xyz="{numbers(bracket.center_mass + (0.002, 0, 0))}" '
                        f'rpy="{numbers(rpy)}"')
    return folder


@pytest.fixture(scope="session")
def top_down():
    """``pose(x=0, z=0.03, yaw=0) -> (4, 4)``: the default gripper's base pose approaching
    along -z and closing along x turned by ``yaw`` (rad) about z, grasp centre (x, 0, z) m."""
    import numpy as np

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    offset = ParallelJawGripper().tcp_offset

    def pose(x: float = 0.0, z: float = 0.03, yaw: float = 0.0):
        c, s = np.cos(yaw), np.sin(yaw)
        out = np.eye(4)
        out[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag(
            [1.0, -1.0, -1.0])
        out[:3, 3] = (x, 0.0, z)
        out[:3, 3] -= out[:3, 2] * offset
        return out

    return pose


@pytest.fixture(scope="session")
def random_poses():
    """``poses(n, seed, spread) -> (n, 4, 4)``: uniformly random rotations (seeded) and
    translations uniform in ``[-spread, spread]`` metres per axis."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    def poses(n: int, seed: int, spread: float):
        rng = np.random.default_rng(seed)
        out = np.tile(np.eye(4), (n, 1, 1))
        out[:, :3, :3] = Rotation.random(n, random_state=seed).as_matrix()
        out[:, :3, 3] = rng.uniform(-spread, spread, (n, 3))
        return out

    return poses


@pytest.fixture
def rollout_steps(monkeypatch):
    """The steps of every ``mujoco.rollout`` call the physics check makes, in order."""
    from meshgrasp.physics import batch

    steps: list[int] = []
    real = batch._Roller.__call__

    def counting(self, initial, control):
        steps.append(control.shape[1])
        return real(self, initial, control)

    monkeypatch.setattr(batch._Roller, "__call__", counting)
    return steps


@pytest.fixture(scope="session")
def cli_parser():
    """:func:`meshgrasp.cli.build_parser`'s parser, built once for the session: parsing
    keeps no state in it (a refusal is the same from a fresh one)."""
    from meshgrasp import cli

    return cli.build_parser()


@pytest.fixture
def one_parser(cli_parser, monkeypatch):
    """:func:`meshgrasp.cli.main` parses with :func:`cli_parser` instead of building every
    command's parser again (about 6 ms a call, most of a quick in-process command's time).
    The parser holds each command module's ``run`` as it was when built: a test that
    patches one puts back the builder this fixture returns (the real one)."""
    from meshgrasp import cli

    real = cli.build_parser
    monkeypatch.setattr(cli, "build_parser", lambda: cli_parser)
    return real
