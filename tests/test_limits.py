"""Sizes beyond meshgrasp.limits are refused up front, by name and with the bound, at every
public entry point and on every command; the bounds themselves are accepted."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshgrasp import cli, limits
from meshgrasp.cli import main
from meshgrasp.dataset import GenerateOptions
from meshgrasp.dataset.executors import run_tasks
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import (
    check_antipodal_sizes,
    sample_antipodal_grasps,
    sample_contacts,
)
from meshgrasp.sampling.contact_sets import check_contact_set_sizes, sample_contact_sets
from meshgrasp.sampling.negatives import sample_negative_grasps
from meshgrasp.statics.wrench import wrench_matrix

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.06)))


def _refused(match: str):
    return pytest.raises(ValueError, match=match)


@pytest.mark.parametrize("keyword, value, named", [
    ("count", limits.MAX_GRASPS + 1, "count must be <= 100,000"),
    ("num_edges", limits.MAX_NUM_EDGES + 1, "num_edges must be <= 256"),
    ("approach_angles", 100_000, "approach_angles must be <= 360"),
    ("rays_per_sample", limits.MAX_RAYS_PER_SAMPLE + 1, "rays_per_sample must be <= 256"),
    ("max_samples", limits.MAX_SAMPLES + 1, "max_samples must be <= 100,000,000"),
    ("batch_size", limits.MAX_BATCH_SIZE + 1, "batch_size must be <= 65,536"),
])
def test_antipodal_sampler_refuses_each_size_beyond_its_bound_by_name(box, keyword, value,
                                                                       named):
    kwargs = {"count": 5, keyword: value}
    with _refused(named):
        sample_antipodal_grasps(box, ParallelJawGripper(), rng=0, **kwargs)


def test_one_sampling_round_holds_bounded_poses_and_rays():
    sizes = dict(num_edges=8, approach_angles=360, rays_per_sample=4, max_samples=None)
    check_antipodal_sizes(100_000, batch_size=None, **sizes)  # the default rounds fit
    with _refused(r"batch_size \* approach_angles must be <= 1,474,560, got 2,949,120 "
                  r"\(gripper poses per sampling round"):
        check_antipodal_sizes(5, batch_size=8192, **sizes)
    with _refused(r"batch_size \* rays_per_sample must be <= 1,048,576"):
        check_antipodal_sizes(5, num_edges=8, approach_angles=1, rays_per_sample=256,
                              max_samples=None, batch_size=8192)


def test_the_bounds_themselves_are_accepted():
    assert check_antipodal_sizes(
        limits.MAX_GRASPS, num_edges=limits.MAX_NUM_EDGES,
        approach_angles=limits.MAX_APPROACH_ANGLES, rays_per_sample=limits.MAX_RAYS_PER_SAMPLE,
        max_samples=limits.MAX_SAMPLES, batch_size=4096) == (
            limits.MAX_GRASPS, 256, 360, 256, limits.MAX_SAMPLES, 4096)
    assert check_contact_set_sizes(limits.MAX_CONTACTS, 1000, num_edges=256,
                                   pool_factor=limits.MAX_POOL_FACTOR) == (64, 1000, 256, 64)


def test_wrench_matrix_refuses_more_cone_edges_than_the_bound_and_takes_the_bound():
    points = np.array([[0.0, 0.0, 0.05], [0.0, 0.0, -0.05]])
    normals = -points
    w = wrench_matrix(points, normals, friction=0.5, num_edges=limits.MAX_NUM_EDGES)
    assert w.shape == (6, 2 * limits.MAX_NUM_EDGES)
    with _refused("num_edges must be <= 256"):  # 100,000 edges once asked numpy for 298 GiB
        wrench_matrix(points, normals, friction=0.5, num_edges=100_000)


def test_surface_points_contact_sets_and_negatives_are_bounded(box):
    with _refused("count must be <= 10,000,000"):
        sample_contacts(box, limits.MAX_POINTS + 1, rng=0)
    with _refused("contacts must be <= 64"):
        sample_contact_sets(box, 65, 5, friction=0.5, rng=0)
    with _refused("pool_factor must be <= 64"):
        sample_contact_sets(box, 3, 5, friction=0.5, pool_factor=65, rng=0)
    with _refused(r"count \* contacts \* pool_factor must be <= 10,000,000"):
        sample_contact_sets(box, 64, 100_000, friction=0.5, pool_factor=64, rng=0)
    with _refused("count must be <= 100,000"):
        sample_negative_grasps(box, ParallelJawGripper(), limits.MAX_GRASPS + 1,
                               friction=0.5, torsion=0.001, num_edges=8,
                               rng=np.random.default_rng(0))
    with _refused("num_edges must be <= 256"):
        sample_negative_grasps(box, ParallelJawGripper(), 3, friction=0.5, torsion=0.001,
                               num_edges=257, rng=np.random.default_rng(0))


@pytest.mark.parametrize("kwargs, named", [
    ({"grasps_per_object": 1_000_000}, "grasps_per_object must be <= 100,000"),
    ({"workers": 100_000}, "workers must be <= 256"),
    ({"sampler_options": {"approach_angles": 100_000}}, "approach_angles must be <= 360"),
    ({"sampler_options": {"num_edges": 100_000}}, "num_edges must be <= 256"),
    ({"sampler_options": {"batch_size": 8192, "approach_angles": 360}},
     r"batch_size \* approach_angles must be <="),
    ({"sampler": "contacts", "contacts": 65}, "contacts must be <= 64"),
    ({"sampler": "contacts", "sampler_options": {"pool_factor": 1000}},
     "pool_factor must be <= 64"),
])
def test_generate_options_refuse_sizes_beyond_the_bounds_before_the_run(kwargs, named):
    with _refused(named):
        GenerateOptions(**kwargs)


def test_run_tasks_refuses_more_workers_than_the_bound_before_starting_any():
    with _refused("workers must be an integer from 1 to 256, got 100000"):
        run_tasks([1], abs, on_result=print, workers=100_000)


@pytest.mark.parametrize("argv, said", [
    (["sample", "assets/mug.obj", "--approach-angles", "100000", "--count", "5"],
     "--approach-angles must be <= 360"),
    (["sample", "assets/mug.obj", "--count", "1000000000"], "--count must be <= 100,000"),
    (["sample", "assets/mug.obj", "--num-edges", "100000"], "--num-edges must be <= 256"),
    (["evaluate", "--num-edges", "20000"], "--num-edges must be <= 256"),
    (["view", "assets/mug.obj", "--count", "1000000"], "--count must be <= 100,000"),
    (["generate", "assets/mug.obj", "--out", "{tmp}/ds", "--workers", "1000"],
     "--workers must be <= 256"),
    (["generate", "assets/mug.obj", "--out", "{tmp}/ds", "--approach-angles", "1000"],
     "--approach-angles must be <= 360"),
    (["simulate", "{tmp}", "--workers", "100000"], "--workers must be <= 256"),
])
def test_every_command_refuses_sizes_beyond_the_bounds_in_one_line(argv, said, tmp_path,
                                                                   capsys, monkeypatch):
    import pathlib

    monkeypatch.chdir(pathlib.Path(__file__).resolve().parents[1])
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and said in err and "Traceback" not in err, err
    assert not (tmp_path / "ds").exists()  # refused before any work


@pytest.mark.parametrize("command, option, bound", [
    ("sample", "--count", limits.MAX_GRASPS), ("sample", "--num-edges", limits.MAX_NUM_EDGES),
    ("sample", "--approach-angles", limits.MAX_APPROACH_ANGLES),
    ("generate", "--count", limits.MAX_GRASPS),
    ("generate", "--workers", limits.MAX_WORKERS), ("generate", "--contacts", limits.MAX_CONTACTS),
    ("evaluate", "--num-edges", limits.MAX_NUM_EDGES), ("view", "--count", limits.MAX_GRASPS),
    ("simulate", "--workers", limits.MAX_WORKERS),
])
def test_help_states_each_bound(command, option, bound):
    sub = cli.build_parser()._subparsers._group_actions[0].choices[command]
    action = next(a for a in sub._actions if option in a.option_strings)
    assert f"{bound:,}" in action.help or f"{bound}" in action.help, action.help
