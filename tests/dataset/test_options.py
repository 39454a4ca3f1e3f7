"""generate's options as one frozen, checked GenerateOptions; stored parameters written
under today's names and read under earlier ones (an older dataset resumes and loads)."""

from __future__ import annotations

import dataclasses
import json

import h5py
import pytest
import trimesh

import meshgrasp
from meshgrasp import dataset
from meshgrasp.dataset import GenerateOptions
from meshgrasp.formats.graspfile import read_params

QUICK = {"grasps_per_object": 2, "executor": "serial", "progress": False}


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    folder = tmp_path_factory.mktemp("objs")
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(folder / "box.obj")
    (folder / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\n"
                                    "f 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    return folder


def _grasp_bytes(out):
    return {p.name: p.read_bytes() for p in sorted((out / "grasps").glob("*.h5"))}


def test_options_give_the_files_their_keywords_give(tmp_path, objects):
    dataset.generate(objects / "box.obj", tmp_path / "k", seed=3, **QUICK)
    dataset.generate(objects / "box.obj", tmp_path / "o",
                     options=GenerateOptions(seed=3, **QUICK))
    assert _grasp_bytes(tmp_path / "k") == _grasp_bytes(tmp_path / "o") != {}


def test_keywords_replace_the_fields_of_the_options_given(tmp_path, objects):
    options = GenerateOptions(seed=3, **QUICK)
    dataset.generate(objects / "box.obj", tmp_path / "d", options=options,
                     grasps_per_object=3)
    params, count = read_params(tmp_path / "d" / "grasps" / "box.h5")
    assert (params["grasps_per_object"], params["seed"], count) == (3, 3, 3)
    assert options.grasps_per_object == 2  # frozen: the caller's options are unchanged


def test_options_are_frozen_and_checking_them_again_changes_nothing(objects):
    options = GenerateOptions(gripper={"type": "parallel_jaw", "max_width": 0.07},
                              metrics="linf, robust", mesh_root=objects, timeout=5)
    assert options.gripper.max_width == 0.07 and options.metrics == ("robust", "linf")
    assert options.mesh_root == objects.resolve() and options.timeout == 5.0
    assert dataclasses.replace(options) == options
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.seed = 1  # type: ignore[misc]
    assert GenerateOptions(sampler="contacts", gripper={"max_width": 0.1}).gripper is None
    with pytest.raises(ValueError, match="^gripper must be a ParallelJawGripper or a dict, "
                                         "got str$"):
        GenerateOptions(gripper="panda")


@pytest.mark.slow  # the check is distributed's own address parser: its import is 0.5 s
@pytest.mark.parametrize("address", ["bogus", "tcp://localhost", "tls://10.0.0.1"])
def test_a_scheduler_address_without_a_port_is_refused_before_the_run(tmp_path, capsys,
                                                                      address):
    with pytest.raises(ValueError, match="^scheduler: missing port number in address"):
        GenerateOptions(executor="dask", scheduler=address)
    out = tmp_path / "data"
    assert meshgrasp.cli.main(["generate", str(tmp_path / "nope.obj"), "--out", str(out),
                               "--executor", "dask", "--scheduler", address,
                               "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "error: --scheduler: missing port number" in err, err
    assert not out.exists()  # no dataset folder made (Dask refused it only on connecting)
    for fine in ("tcp://localhost:8786", "localhost:8786", "inproc://10.0.0.1/1/2"):
        assert GenerateOptions(executor="dask", scheduler=fine).scheduler == fine


def test_the_output_parameters_name_contacts_only_for_contact_sets():
    assert GenerateOptions(sampler="contacts", contacts=4).params()["contacts"] == 4
    assert GenerateOptions(contacts=4).params()["contacts"] is None
    assert "contacts_per_set" not in GenerateOptions(sampler="contacts").params()


@pytest.mark.parametrize("keywords, message", [
    ({"grasps_per_objects": 2}, r"^generate\(\) got an unexpected keyword argument "
                                r"'grasps_per_objects'$"),
    ({"contacts_per_set": 4}, r"'contacts_per_set' \(now 'contacts'\)$"),
])
def test_an_unknown_keyword_is_a_type_error_naming_it(tmp_path, objects, keywords, message):
    with pytest.raises(TypeError, match=message):
        dataset.generate(objects / "box.obj", tmp_path / "d", **keywords)
    assert not (tmp_path / "d").exists()


def test_options_of_another_type_are_refused(tmp_path, objects):
    with pytest.raises(TypeError, match="^options must be a GenerateOptions, got dict$"):
        dataset.generate(objects / "box.obj", tmp_path / "d", options=dict(QUICK))


def test_generate_options_is_public():
    assert meshgrasp.GenerateOptions is GenerateOptions
    assert "GenerateOptions" in meshgrasp.__all__ and "GenerateOptions" in dataset.__all__


def _store_under_the_old_key(out):
    """Make ``out`` look written before ``contacts_per_set`` became ``contacts``."""
    def rename(params):
        assert "contacts_per_set" not in params
        params["contacts_per_set"] = params.pop("contacts")
        return params

    manifest = json.loads((out / "manifest.json").read_text())
    manifest["params"] = rename(manifest["params"])
    (out / "manifest.json").write_text(json.dumps(manifest))
    for path in (out / "grasps").glob("*.h5"):
        with h5py.File(path, "r+") as f:
            params = rename(json.loads(f["meta/params"][()]))
            del f["meta/params"]
            f["meta/params"] = json.dumps(params, sort_keys=True)


def test_an_older_contact_set_dataset_resumes_loads_and_is_rewritten_new(tmp_path, objects):
    out = tmp_path / "d"
    options = GenerateOptions(sampler="contacts", contacts=4, **QUICK)
    dataset.generate([objects / "box.obj", objects / "nan.obj"], out, options=options)
    _store_under_the_old_key(out)
    again = dataset.generate([objects / "box.obj", objects / "nan.obj"], out, options=options)
    assert (again.skipped, again.done, again.failed) == (1, 0, 1)  # box kept, nan retried
    assert dataset.load(out)["contacts"].shape == (2, 4, 3)
    assert json.loads((out / "manifest.json").read_text())["params"]["contacts"] == 4
    with pytest.raises(ValueError, match=r"contacts: 4 -> 5"):  # still compared, renamed
        dataset.generate(objects / "box.obj", out, options=dataclasses.replace(options,
                                                                                contacts=5))


def test_an_older_dataset_with_no_finished_object_loads_empty_with_its_contacts(tmp_path,
                                                                                objects):
    out = tmp_path / "d"
    dataset.generate(objects / "nan.obj", out, sampler="contacts", contacts=5, **QUICK)
    _store_under_the_old_key(out)
    assert dataset.load(out)["contacts"].shape == (0, 5, 3)
