"""The samplers' entry points refuse what a script hands them by mistake, by name: a mesh
path or a trimesh mesh where a loaded object goes, a gripper that is not one, a seed numpy
cannot take (audit A8: each failed deep inside with an AttributeError or numpy's
SeedSequence message)."""

import numpy as np
import pytest
import trimesh

from meshgrasp import (
    ParallelJawGripper,
    load_object,
    sample_antipodal_grasps,
    sample_contact_sets,
    sample_contacts,
)


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))


@pytest.mark.parametrize("wrong", ["box.obj", trimesh.creation.box(extents=(0.05, 0.04, 0.1)),
                                   ParallelJawGripper()], ids=["path", "trimesh", "gripper"])
@pytest.mark.parametrize("call", [
    lambda obj: sample_antipodal_grasps(obj, ParallelJawGripper(), 2, rng=0),
    lambda obj: sample_contacts(obj, 2, rng=0),
    lambda obj: sample_contact_sets(obj, 3, 2, friction=0.5, rng=0),
], ids=["antipodal", "contacts", "contact_sets"])
def test_an_object_that_is_not_loaded_is_refused_by_name(call, wrong):
    with pytest.raises(ValueError, match=r"obj must be a GraspObject \(meshgrasp.load_object\)"):
        call(wrong)


@pytest.mark.parametrize("wrong", [None, "franka"])
def test_a_gripper_that_is_not_one_is_refused_by_name(box, wrong):
    with pytest.raises(ValueError, match="gripper must be a ParallelJawGripper"):
        sample_antipodal_grasps(box, wrong, 2, rng=0)


@pytest.mark.parametrize("rng", [0.5, -1, "seed", True])
@pytest.mark.parametrize("call", [
    lambda obj, rng: sample_antipodal_grasps(obj, ParallelJawGripper(), 2, rng=rng),
    lambda obj, rng: sample_contacts(obj, 2, rng=rng),
    lambda obj, rng: sample_contact_sets(obj, 3, 2, friction=0.5, rng=rng),
], ids=["antipodal", "contacts", "contact_sets"])
def test_a_seed_numpy_cannot_take_is_refused_by_name(box, call, rng):
    with pytest.raises(ValueError, match="rng must be None, an int seed >= 0 or a numpy"):
        call(box, rng)


def test_a_seed_and_its_generator_sample_the_same_contacts(box):
    by_seed = sample_contacts(box, 4, rng=7)
    by_generator = sample_contacts(box, 4, rng=np.random.default_rng(7))
    assert all(np.array_equal(a, b) for a, b in zip(by_seed, by_generator, strict=True))
