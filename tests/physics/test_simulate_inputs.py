"""simulate_grasps refuses a seed numpy cannot take by name, before it builds anything
(audit A8: numpy's 'SeedSequence expects int or sequence of ints', after the object's
convex decomposition)."""

import numpy as np
import pytest
import trimesh

from meshgrasp import ParallelJawGripper, load_object
from meshgrasp.physics import simulate_grasps


@pytest.mark.parametrize("rng", [0.5, "seed"])
def test_a_seed_numpy_cannot_take_is_refused_by_name(rng, monkeypatch):
    import meshgrasp.physics.simulate as simulate

    def no_decomposition(*args, **kwargs):  # the check comes first
        raise AssertionError("simulation_object ran before rng was checked")

    monkeypatch.setattr(simulate, "simulation_object", no_decomposition)
    box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    with pytest.raises(ValueError, match="rng must be None, an int seed >= 0 or a numpy"):
        simulate_grasps(box, ParallelJawGripper(), np.eye(4)[None], rng=rng)
