"""The bad-input harness's fixtures and table (used by ``tests/test_bad_inputs.py``).

:func:`build_fixtures` writes, into one folder, every input the table's command lines
name: a small box mesh and a second object, a real grasp file sampled on the box, a small
dataset generated over both objects, broken files (a truncated and a non-grasp HDF5, text
named ``.h5``, a PNG named ``.obj``, a JSON manifest holding a list), pose files with NaN,
inf, scaled, reflected and zero rotations and NaN widths (ACRONYM layout ``.h5``,
``(n, 4, 4)`` ``.npy``, ``.npz``, GraspGen ``.json``), a dataset with one truncated grasp
file, and symbolic links to the device files ``/dev/full`` and
``/dev/null`` (a link, not the device itself: a command that replaces the link instead of
refusing it replaces only the link, which the harness sees).

:data:`CASES` is the table: one :class:`Case` per command line, with ``{NAME}``
placeholders for the fixtures' paths (``{out}`` is an empty folder for outputs) and the
words the one-line error must contain.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import shutil

import numpy as np

__all__ = ["Case", "CASES", "PROCESS_ONLY_CASES", "build_fixtures", "fill", "row"]

# A 1x1 PNG (signature, IHDR, IDAT, IEND): an image, not a mesh, whatever its suffix.
PNG_BYTES = bytes.fromhex(
    "89504e470d0a1a0a0000000d49484452000000010000000108060000001f15c489"
    "0000000d49444154789c6360000002000154a24f5d0000000049454e44ae426082")


@dataclasses.dataclass(frozen=True)
class Case:
    """One bad command line.

    Attributes
    ----------
    id : str
        The test id.
    argv : tuple of str
        The command line after ``meshgrasp``; ``{NAME}`` is the fixture ``NAME``'s path.
    words : tuple of str
        Words the one error line must contain (also placeholders), e.g. the option or the
        file it blames and what was wrong.
    full_disk : bool
        Run on a full disk: every file opened for writing below the fixtures fails with
        ``ENOSPC`` after half of its first write.
    """

    id: str
    argv: tuple[str, ...]
    words: tuple[str, ...]
    full_disk: bool = False


def fill(template: str, paths: dict[str, pathlib.Path]) -> str:
    """``template`` with every ``{NAME}`` replaced by ``paths[NAME]``."""
    return template.format(**{k: str(v) for k, v in paths.items()})


def _grasp_file_variant(source: pathlib.Path, target: pathlib.Path, edit: str) -> None:
    """A copy of the grasp file ``source`` with its first pose (or width) spoiled."""
    import h5py

    shutil.copyfile(source, target)
    with h5py.File(target, "r+") as f:
        transforms = f["grasps/transforms"]
        t = np.array(transforms)
        if edit == "nan":
            t[0, 0, 0] = np.nan
        elif edit == "inf":
            t[0, :3, 3] = np.inf
        elif edit == "scaled":
            t[0, :3, :3] *= 2.0
        elif edit == "reflected":
            t[0, :3, 0] *= -1.0
        elif edit == "zero":
            t[0, :3, :3] = 0.0
        elif edit == "nan_width":
            widths = np.array(f["grasps/widths"])
            widths[0] = np.nan
            f["grasps/widths"][...] = widths
        elif edit == "no_transforms":
            del f["grasps/transforms"]
        elif edit == "no_widths":
            del f["grasps/widths"]
        elif edit == "rot3x3":
            del f["grasps/transforms"]
            f["grasps/transforms"] = t[:, :3, :3]
        else:  # pragma: no cover - a typo in the table
            raise ValueError(edit)
        if edit in ("nan", "inf", "scaled", "reflected", "zero"):
            transforms[...] = t


def build_fixtures(root: pathlib.Path, run) -> dict[str, pathlib.Path]:
    """Write every input of the table into ``root``; returns the placeholder paths.

    Parameters
    ----------
    root : pathlib.Path
        An empty folder.
    run : callable
        ``run(argv) -> int``: the command line (``meshgrasp.cli.main``), used to sample
        the grasp file and generate the dataset.

    Returns
    -------
    dict of str to pathlib.Path
        ``inputs`` (the folder of input files), ``ds`` (the dataset), ``out`` (an empty
        folder for outputs) and one entry per file.
    """
    import h5py
    import trimesh

    inputs, out = root / "inputs", root / "out"
    inputs.mkdir()
    out.mkdir()
    p: dict[str, pathlib.Path] = {"root": root, "inputs": inputs, "out": out,
                                 "ds": root / "ds"}
    p["box"] = inputs / "box.obj"
    trimesh.creation.box(extents=[0.05, 0.04, 0.1]).export(p["box"])
    p["cyl"] = inputs / "cyl.obj"
    trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24).export(p["cyl"])
    p["grasps"] = inputs / "g.h5"
    assert run(["sample", str(p["box"]), "--count", "3", "--seed", "1",
                "--out", str(p["grasps"])]) == 0
    p["npz"] = inputs / "g.npz"
    assert run(["sample", str(p["box"]), "--count", "5", "--out", str(p["npz"])]) == 0
    assert run(["generate", str(p["box"]), str(p["cyl"]), "--out", str(p["ds"]),
                "--grasps-per-object", "5", "--executor", "serial", "--no-progress"]) == 0
    # a dataset whose one object is keyed "manifest" (its GraspGen file: manifest.json)
    p["keyed"] = inputs / "keyed" / "manifest.obj"
    p["keyed"].parent.mkdir()
    shutil.copyfile(p["box"], p["keyed"])
    p["ds_keyed"] = root / "ds_keyed"
    assert run(["generate", str(p["keyed"]), "--out", str(p["ds_keyed"]),
                "--grasps-per-object", "3", "--executor", "serial", "--no-progress"]) == 0
    p["ds_manifest"] = p["ds"] / "manifest.json"
    p["ds_grasps"] = p["ds"] / "grasps" / "box.h5"

    p["truncated"] = inputs / "truncated.h5"
    p["truncated"].write_bytes(p["grasps"].read_bytes()[:100])
    p["not_grasp"] = inputs / "not_grasp.h5"
    with h5py.File(p["not_grasp"], "w") as f:
        f["temperature"] = np.arange(5.0)
    p["text_h5"] = inputs / "text.h5"
    p["text_h5"].write_text("these are not grasps\n")
    p["png_obj"] = inputs / "image.obj"
    p["png_obj"].write_bytes(PNG_BYTES)
    p["empty_obj"] = inputs / "empty.obj"
    p["empty_obj"].write_text("")
    p["bad_json"] = inputs / "bad.json"
    p["bad_json"].write_text('{"points": [[0, 0, 0]], "normals": ')
    p["list_manifest"] = inputs / "list_manifest" / "manifest.json"
    p["list_manifest"].parent.mkdir()
    p["list_manifest"].write_text(json.dumps([1, 2]))
    p["text_gripper"] = inputs / "gripper.json"
    p["text_gripper"].write_text("{not json")

    for edit in ("nan", "inf", "scaled", "reflected", "zero", "nan_width",
                 "no_transforms", "no_widths", "rot3x3"):
        p[f"poses_{edit}"] = inputs / f"poses_{edit}.h5"
        _grasp_file_variant(p["grasps"], p[f"poses_{edit}"], edit)
    with h5py.File(p["grasps"], "r") as f:
        transforms = np.array(f["grasps/transforms"])
    for edit, spoil in (("nan", lambda t: t.__setitem__((0, 1, 1), np.nan)),
                        ("scaled", lambda t: t.__setitem__((0, slice(0, 3), 2), 3.0))):
        t = transforms.copy()
        spoil(t)
        p[f"npy_{edit}"] = inputs / f"poses_{edit}.npy"
        np.save(p[f"npy_{edit}"], t)

    # GraspGen .json and .npz poses, one scaled or NaN
    p["graspgen_scaled"] = inputs / "graspgen_scaled.json"
    spoilt = transforms.copy()
    spoilt[1, :3, :3] *= 1.5
    p["graspgen_scaled"].write_text(json.dumps({
        "object": {"file": str(p["box"]), "scale": 1.0},
        "grasps": {"transforms": spoilt.tolist(),
                   "object_in_gripper": [True] * len(spoilt)}}))
    p["npz_nan"] = inputs / "poses_nan.npz"
    spoilt = transforms.copy()
    spoilt[2, 2, 3] = np.nan
    np.savez(p["npz_nan"], poses=spoilt)
    # GraspNet (n, 17) grasps, one with a NaN width; text named .npy and .npz
    graspnet = np.zeros((3, 17))
    graspnet[:, 1] = 0.04
    graspnet[:, 4:13] = np.eye(3).ravel()
    graspnet[1, 1] = np.nan
    p["graspnet_nan"] = inputs / "graspnet_nan.npy"
    np.save(p["graspnet_nan"], graspnet)
    p["text_npy"] = inputs / "text.npy"
    p["text_npy"].write_text("not an array\n")
    p["text_npz"] = inputs / "text.npz"
    p["text_npz"].write_text("not an archive\n")
    # a grasp for `evaluate FILE` whose friction is a string
    p["friction_text"] = inputs / "friction_text.json"
    p["friction_text"].write_text(json.dumps({
        "points": [[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]],
        "normals": [[1, 0, 0], [-1, 0, 0], [-1, 0, 0]], "friction": "0.5"}))
    # a dataset with one damaged grasp file
    p["ds_damaged"] = root / "ds_damaged"
    shutil.copytree(p["ds"], p["ds_damaged"])
    damaged = p["ds_damaged"] / "grasps" / "cyl.h5"
    damaged.write_bytes(damaged.read_bytes()[:100])

    p["dev_full"] = out / "full_link"
    os.symlink("/dev/full", p["dev_full"])
    p["dev_null"] = out / "null_link"
    os.symlink("/dev/null", p["dev_null"])
    p["dev_full_rrd"] = out / "full_link.rrd"
    os.symlink("/dev/full", p["dev_full_rrd"])
    return p


def row(id: str, argv: str, *words: str, full_disk: bool = False) -> Case:
    """A :class:`Case` from a command line written as one string (split on spaces)."""
    return Case(id, tuple(argv.split()), words, full_disk)


#: The table. ``{out}/NAME`` outputs are new paths; ``--executor serial --no-progress``
#: keeps ``generate`` in this process.
CASES: list[Case] = [
    # -------------------------------------------------------------------------- sample
    row("sample-png-named-obj", "sample {png_obj}", "image.obj"),
    row("sample-missing-mesh", "sample {inputs}/nope.obj", "nope.obj"),
    row("sample-text-h5-as-mesh", "sample {text_h5}", "text.h5"),
    row("sample-folder-as-mesh", "sample {inputs}", "{inputs}"),
    row("sample-count-0", "sample {box} --count 0", "--count"),
    row("sample-count-negative", "sample {box} --count -5", "--count"),
    row("sample-count-not-int", "sample {box} --count 2.5", "--count"),
    row("sample-friction-nan", "sample {box} --friction nan", "--friction"),
    row("sample-friction-inf", "sample {box} --friction inf", "--friction"),
    row("sample-friction-negative", "sample {box} --friction -1", "--friction"),
    row("sample-torsion-negative", "sample {box} --torsion -1", "--torsion"),
    row("sample-torsion-nan", "sample {box} --torsion nan", "--torsion"),
    row("sample-num-edges-2", "sample {box} --num-edges 2", "--num-edges"),
    row("sample-approach-angles-0", "sample {box} --approach-angles 0", "--approach-angles"),
    row("sample-negatives-1.5", "sample {box} --negatives 1.5", "--negatives"),
    row("sample-negatives-nan", "sample {box} --negatives nan", "--negatives"),
    row("sample-scale-0", "sample {box} --scale 0", "--scale"),
    row("sample-scale-nan", "sample {box} --scale nan", "--scale"),
    row("sample-scale-inf", "sample {box} --scale inf", "--scale"),
    row("sample-max-width-negative", "sample {box} --max-width -0.01", "--max-width"),
    row("sample-max-width-nan", "sample {box} --max-width nan", "--max-width"),
    row("sample-seed-negative", "sample {box} --seed -1", "--seed"),
    row("sample-gripper-not-grasp-h5", "sample {box} --gripper {not_grasp}", "--gripper"),
    row("sample-gripper-broken-json", "sample {box} --gripper {text_gripper}", "--gripper"),
    row("sample-gripper-unknown", "sample {box} --gripper nosuch", "--gripper"),
    row("sample-out-is-the-mesh", "sample {box} --count 5 --out {box}", "--out"),
    row("sample-out-is-rrd", "sample {box} --count 5 --out {out}/same.h5 --rrd {out}/same.h5",
        "same.h5"),
    row("sample-out-folder", "sample {box} --out {out}", "--out"),
    row("sample-out-proc", "sample {box} --out /proc/x.h5", "--out", "/proc"),
    row("sample-out-sys", "sample {box} --out /sys/x.h5", "--out", "/sys"),
    row("sample-rrd-proc", "sample {box} --rrd /proc/x.rrd", "--rrd", "/proc"),
    row("sample-out-dev-full", "sample {box} --count 5 --out /dev/full", "--out", "/dev/full"),
    row("sample-out-dev-null", "sample {box} --count 5 --out /dev/null", "--out", "/dev/null"),
    row("sample-out-link-dev-full", "sample {box} --count 5 --out {dev_full}", "--out"),
    row("sample-out-link-dev-null", "sample {box} --count 5 --out {dev_null}", "--out"),
    row("sample-rrd-dev-null", "sample {box} --count 5 --rrd /dev/null", "--rrd"),
    row("sample-full-disk-h5", "sample {box} --count 5 --out {out}/full.h5", "full.h5",
        full_disk=True),
    row("sample-full-disk-npz", "sample {box} --count 5 --out {out}/full.npz", "full.npz",
        full_disk=True),
    row("sample-full-disk-rrd", "sample {box} --count 5 --rrd {out}/full.rrd", "full.rrd",
        full_disk=True),
    row("sample-friction-1e300", "sample {box} --friction 1e300 --count 5", "--friction"),
    row("sample-friction-1e10", "sample {box} --friction 1e10 --count 5", "--friction"),
    row("sample-torsion-1e300", "sample {box} --torsion 1e300 --count 5", "--torsion"),
    row("sample-out-dataset-manifest", "sample {box} --count 5 --out {ds_manifest}", "--out"),
    row("sample-gripper-negative-width", 'sample {box} --gripper {{"max_width":-1}}', "max_width"),
    row("sample-gripper-unknown-field", 'sample {box} --gripper {{"bogus":1}}', "gripper", "bogus"),
    row("sample-empty-obj", "sample {empty_obj}", "empty.obj"),
    # ------------------------------------------------------------------------ evaluate
    row("evaluate-not-grasp-h5", "evaluate {not_grasp}", "not_grasp.h5"),
    row("evaluate-text-h5", "evaluate {text_h5}", "text.h5"),
    row("evaluate-truncated-h5", "evaluate {truncated}", "truncated.h5"),
    row("evaluate-broken-json", "evaluate {bad_json}", "bad.json"),
    row("evaluate-friction-nan", "evaluate --friction nan", "--friction"),
    row("evaluate-friction-negative", "evaluate --friction -1", "--friction"),
    row("evaluate-num-edges-2", "evaluate --num-edges 2", "--num-edges"),
    row("evaluate-poses-nan", "evaluate --poses {poses_nan}", "poses_nan.h5"),
    row("evaluate-poses-inf", "evaluate --poses {poses_inf}", "poses_inf.h5"),
    row("evaluate-poses-scaled", "evaluate --poses {poses_scaled}", "poses_scaled.h5"),
    row("evaluate-poses-reflected", "evaluate --poses {poses_reflected}", "poses_reflected.h5"),
    row("evaluate-poses-zero", "evaluate --poses {poses_zero}", "poses_zero.h5"),
    row("evaluate-poses-no-transforms", "evaluate --poses {poses_no_transforms}",
        "poses_no_transforms.h5"),
    row("evaluate-poses-3x3", "evaluate --poses {poses_rot3x3} --mesh {box}", "poses_rot3x3.h5"),
    row("evaluate-npy-nan", "evaluate --poses {npy_nan} --mesh {box}", "poses_nan.npy"),
    row("evaluate-npy-scaled", "evaluate --poses {npy_scaled} --mesh {box}", "poses_scaled.npy"),
    row("evaluate-poses-truncated", "evaluate --poses {truncated} --mesh {box}", "truncated.h5"),
    row("evaluate-poses-not-grasp", "evaluate --poses {not_grasp} --mesh {box}", "not_grasp.h5"),
    row("evaluate-poses-text-h5", "evaluate --poses {text_h5} --mesh {box}", "text.h5"),
    row("evaluate-poses-mesh-png", "evaluate --poses {grasps} --mesh {png_obj}", "image.obj"),
    row("evaluate-poses-missing-mesh-root", "evaluate --poses {grasps} --mesh-root /nonexistent",
        "--mesh-root"),
    row("evaluate-poses-gripper-not-grasp", "evaluate --poses {grasps} --gripper {not_grasp}",
        "--gripper"),
    row("evaluate-out-is-the-poses", "evaluate --poses {grasps} --out {grasps}", "--out"),
    row("evaluate-out-is-the-mesh", "evaluate --poses {grasps} --mesh {box} --out {box}", "--out"),
    row("evaluate-out-folder", "evaluate --poses {grasps} --out {out}", "--out"),
    row("evaluate-out-proc", "evaluate --poses {grasps} --out /proc/x.npz", "--out", "/proc"),
    row("evaluate-out-link-dev-full", "evaluate --poses {grasps} --out {dev_full}", "--out"),
    row("evaluate-out-dev-full", "evaluate --poses {grasps} --out /dev/full", "--out"),
    row("evaluate-top-k-0", "evaluate --poses {grasps} --top-k 0", "--top-k"),
    row("evaluate-scale-0", "evaluate --poses {grasps} --scale 0", "--scale"),
    row("evaluate-full-disk-npz", "evaluate --poses {grasps} --out {out}/full.npz", "full.npz",
        full_disk=True),
    row("evaluate-out-is-the-npz-poses", "evaluate --poses {npz} --mesh {box} --out {npz}",
        "--out"),
    row("evaluate-graspgen-scaled", "evaluate --poses {graspgen_scaled}", "graspgen_scaled.json"),
    row("evaluate-npz-nan", "evaluate --poses {npz_nan} --mesh {box}", "poses_nan.npz"),
    row("evaluate-friction-text", "evaluate {friction_text}", "friction"),
    row("evaluate-friction-1e300", "evaluate --friction 1e300", "--friction"),
    row("evaluate-torsion-1e300", "evaluate --torsion 1e300", "--torsion"),
    row("evaluate-poses-missing", "evaluate --poses {inputs}/nope.npy --mesh {box}", "nope.npy"),
    row("evaluate-poses-text-npy", "evaluate --poses {text_npy} --mesh {box}", "text.npy"),
    row("evaluate-poses-text-npz", "evaluate --poses {text_npz} --mesh {box}", "text.npz"),
    row("evaluate-poses-gripper-negative", 'evaluate --poses {grasps} --gripper {{"max_width":-1}}',
        "max_width"),
    row("evaluate-poses-folder", "evaluate --poses {ds} --mesh {box}", "--poses"),
    row("evaluate-poses-scale-nan", "evaluate --poses {grasps} --mesh {box} --scale nan",
        "--scale"),
    # ------------------------------------------------------------------------ generate
    row("generate-missing-object", "generate {inputs}/nope.obj --out {out}/d --executor serial "
        "--no-progress", "nope.obj"),
    row("generate-out-proc", "generate {box} --out /proc/ds --executor serial --no-progress",
        "--out", "/proc"),
    row("generate-out-sys", "generate {box} --out /sys/ds --executor serial --no-progress",
        "--out", "/sys"),
    row("generate-out-is-a-file", "generate {box} --out {box} --executor serial --no-progress",
        "--out"),
    row("generate-out-dev-null", "generate {box} --out /dev/null --executor serial --no-progress",
        "--out"),
    row("generate-other-parameters", "generate {box} --out {ds} --friction 0.9 --executor serial "
        "--no-progress", "{ds}"),
    row("generate-grasps-0", "generate {box} --out {out}/d --grasps-per-object 0",
        "--grasps-per-object"),
    row("generate-workers-0", "generate {box} --out {out}/d --workers 0", "--workers"),
    row("generate-friction-nan", "generate {box} --out {out}/d --friction nan", "--friction"),
    row("generate-timeout-negative", "generate {box} --out {out}/d --timeout -1", "--timeout"),
    row("generate-scale-0", "generate {box} --out {out}/d --scale 0", "--scale"),
    row("generate-density-negative", "generate {box} --out {out}/d --density -1", "--density"),
    row("generate-metrics-unknown", "generate {box} --out {out}/d --metrics bogus", "--metrics"),
    row("generate-contacts-1", "generate {box} --out {out}/d --sampler contacts --contacts 1",
        "--contacts"),
    row("generate-mesh-root-missing", "generate {box} --out {out}/d --mesh-root /nonexistent",
        "--mesh-root"),
    row("generate-full-disk-h5", "generate {box} --out {out}/full --grasps-per-object 5 "
        "--executor serial --no-progress", "full", full_disk=True),
    row("generate-out-link-dev-null", "generate {box} --out {dev_null} --executor serial "
        "--no-progress", "--out"),
    row("generate-list-manifest", "generate {box} --out {inputs}/list_manifest --executor serial "
        "--no-progress", "manifest.json"),
    row("generate-objects-broken-json", "generate {bad_json} --out {out}/d --executor serial "
        "--no-progress", "bad.json"),
    row("generate-gripper-not-grasp-h5", "generate {box} --out {out}/d --gripper {not_grasp} "
        "--executor serial --no-progress", "--gripper"),
    row("generate-objects-list-manifest", "generate {list_manifest} --out {out}/d "
        "--executor serial "
        "--no-progress", "manifest.json"),
    row("generate-objects-glob-matches-nothing", "generate {inputs}/*.nothing --out {out}/d "
        "--executor serial --no-progress", "*.nothing"),
    # ---------------------------------------------------------------------------- view
    row("view-png-named-obj", "view {png_obj} --save {out}/v.rrd", "image.obj"),
    row("view-truncated-h5", "view {truncated} --save {out}/v.rrd", "truncated.h5"),
    row("view-not-grasp-h5", "view {not_grasp} --save {out}/v.rrd", "not_grasp.h5"),
    row("view-text-h5", "view {text_h5} --save {out}/v.rrd", "text.h5"),
    row("view-no-transforms", "view {poses_no_transforms} --save {out}/v.rrd",
        "poses_no_transforms.h5"),
    row("view-no-widths", "view {poses_no_widths} --save {out}/v.rrd", "poses_no_widths.h5"),
    row("view-3x3", "view {poses_rot3x3} --mesh {box} --save {out}/v.rrd", "poses_rot3x3.h5"),
    row("view-nan-width", "view {poses_nan_width} --save {out}/v.rrd", "poses_nan_width.h5"),
    row("view-nan", "view {poses_nan} --save {out}/v.rrd", "poses_nan.h5"),
    row("view-inf", "view {poses_inf} --save {out}/v.rrd", "poses_inf.h5"),
    row("view-scaled", "view {poses_scaled} --save {out}/v.rrd", "poses_scaled.h5"),
    row("view-reflected", "view {poses_reflected} --save {out}/v.rrd", "poses_reflected.h5"),
    row("view-zero", "view {poses_zero} --save {out}/v.rrd", "poses_zero.h5"),
    row("view-missing", "view {inputs}/nope.h5 --save {out}/v.rrd", "nope.h5"),
    row("view-save-is-the-source", "view {grasps} --save {grasps}", "--save"),
    row("view-save-is-the-mesh", "view {grasps} --mesh {box} --save {box}", "--save"),
    row("view-save-folder", "view {grasps} --save {out}", "--save"),
    row("view-save-proc", "view {grasps} --save /proc/x.rrd", "--save", "/proc"),
    row("view-save-link-dev-full", "view {grasps} --save {dev_full}", "--save"),
    row("view-save-dev-null", "view {grasps} --save /dev/null", "--save"),
    row("view-max-grasps-negative", "view {grasps} --max-grasps -1 --save {out}/v.rrd",
        "--max-grasps"),
    row("view-count-0", "view {box} --count 0 --save {out}/v.rrd", "--count"),
    row("view-full-disk-rrd", "view {grasps} --save {out}/full.rrd", "full.rrd",
        full_disk=True),
    row("view-save-rrd-link-dev-full", "view {grasps} --save {dev_full_rrd}", "--save"),
    row("view-object-unknown", "view {ds} --object nosuch --save {out}/v.rrd", "nosuch"),
    row("view-replay-out-of-range", "view {grasps} --replay 999 --save {out}/v.rrd", "--replay"),
    row("view-sheet-not-png", "view {ds} --sheet {out}/sheet.txt", "--sheet"),
    row("view-sheet-is-the-manifest", "view {ds} --sheet {ds_manifest}", "--sheet"),
    row("view-damaged-dataset-object", "view {ds_damaged} --object cyl --save {out}/v.rrd",
        "cyl.h5"),
    row("view-mesh-png", "view {grasps} --mesh {png_obj} --save {out}/v.rrd", "image.obj"),
    row("view-mesh-root-missing", "view {grasps} --mesh-root /nonexistent --save {out}/v.rrd",
        "--mesh-root"),
    row("view-gripper-not-grasp-h5", "view {box} --gripper {not_grasp} --save {out}/v.rrd",
        "--gripper"),
    row("view-friction-nan", "view {box} --friction nan --save {out}/v.rrd", "--friction"),
    row("view-spawn-headless", "view {grasps} --spawn", "cannot spawn", "display"),
    row("view-sheet-proc", "view {ds} --sheet /proc/x.png", "--sheet", "/proc"),
    row("view-list-manifest", "view {inputs}/list_manifest --save {out}/v.rrd",
        "manifest.json"),
    row("view-color-by-unknown", "view {grasps} --color-by bogus --save {out}/v.rrd",
        "--color-by"),
    # -------------------------------------------------------------------------- export
    row("export-parquet-is-the-manifest", "export {ds} --parquet {ds_manifest}", "--parquet"),
    row("export-parquet-is-a-grasp-file", "export {ds} --parquet {ds_grasps}", "--parquet"),
    row("export-parquet-proc", "export {ds} --parquet /proc/x.parquet", "--parquet", "/proc"),
    row("export-parquet-link-dev-full", "export {ds} --parquet {dev_full}", "--parquet"),
    row("export-parquet-dev-null", "export {ds} --parquet /dev/null", "--parquet"),
    row("export-parquet-folder", "export {ds} --parquet {out}", "--parquet"),
    row("export-not-a-dataset", "export {inputs} --parquet {out}/x.parquet", "{inputs}"),
    row("export-missing-dataset", "export {inputs}/nope --parquet {out}/x.parquet", "nope"),
    row("export-min-epsilon-nan", "export {ds} --parquet {out}/x.parquet --min-epsilon nan",
        "--min-epsilon"),
    row("export-no-output", "export {ds}", "--parquet"),
    row("export-full-disk-parquet", "export {ds} --parquet {out}/full.parquet", "full.parquet",
        full_disk=True),
    row("export-graspgen-object-keyed-manifest", "export {ds_keyed} --graspgen {ds_keyed}",
        "--graspgen", "manifest.json"),
    row("export-graspgen-full-disk", "export {ds} --graspgen {out}/gg", "gg", full_disk=True),
    row("export-graspnet-full-disk", "export {ds} --graspnet {out}/gn", "gn", full_disk=True),
    row("export-graspgen-is-a-file", "export {ds} --graspgen {box}", "box.obj", "folder"),
    row("export-graspgen-proc", "export {ds} --graspgen /proc/gg", "--graspgen", "/proc"),
    row("export-list-manifest", "export {inputs}/list_manifest --parquet {out}/x.parquet",
        "manifest.json"),
    row("export-damaged-dataset", "export {ds_damaged} --parquet {out}/x.parquet", "cyl.h5"),
    row("export-parquet-is-graspnet-objects",
        "export {ds} --graspnet {out}/gn --parquet {out}/gn/objects.json", "--parquet",
        "--graspnet"),
    row("export-min-epsilon-negative", "export {ds} --parquet {out}/x.parquet --min-epsilon -1",
        "--min-epsilon"),
    # --------------------------------------------------------------------------- scene
    row("scene-missing-object", "scene {inputs}/nope.obj --out {out}/s --executor serial "
        "--no-progress", "nope.obj"),
    row("scene-count-0", "scene {box} --out {out}/s --count 0", "--count"),
    row("scene-count-2e6", "scene {box} --out {out}/s --count 2000000", "--count"),
    row("scene-objects-reversed", "scene {box} --out {out}/s --objects-per-scene 5..2",
        "--objects-per-scene"),
    row("scene-objects-not-a-range", "scene {box} --out {out}/s --objects-per-scene three",
        "--objects-per-scene"),
    row("scene-views-65", "scene {box} --out {out}/s --views 65", "--views"),
    row("scene-table-zero", "scene {box} --out {out}/s --table 1,0,1", "--table"),
    row("scene-approach-200", "scene {box} --out {out}/s --max-approach-angle 200",
        "--max-approach-angle"),
    row("scene-grasps-missing", "scene {box} --out {out}/s --grasps {inputs}/nope",
        "--grasps", "nope"),
    row("scene-out-is-a-file", "scene {box} --out {box} --executor serial --no-progress",
        "--out"),
    row("scene-full-disk", "scene {box} --out {out}/full --count 1 --views 0 "
        "--grasps-per-object 5 --executor serial --no-progress", "full", full_disk=True),
    # ------------------------------------------------------------------------ simulate
    row("simulate-truncated-h5", "simulate {truncated}", "truncated.h5"),
    row("simulate-not-grasp-h5", "simulate {not_grasp}", "not_grasp.h5"),
    row("simulate-text-h5", "simulate {text_h5}", "text.h5"),
    row("simulate-missing", "simulate {inputs}/nope.h5", "nope.h5"),
    row("simulate-scaled", "simulate {poses_scaled}", "poses_scaled.h5"),
    row("simulate-nan", "simulate {poses_nan}", "poses_nan.h5"),
    row("simulate-reflected", "simulate {poses_reflected}", "poses_reflected.h5"),
    row("simulate-nan-width", "simulate {poses_nan_width}", "poses_nan_width.h5"),
    row("simulate-list-manifest", "simulate {inputs}/list_manifest", "list_manifest"),
    row("simulate-mass-negative", "simulate {grasps} --mass -1", "--mass"),
    row("simulate-mass-nan", "simulate {grasps} --mass nan", "--mass"),
    row("simulate-force-limit-0", "simulate {grasps} --force-limit 0", "--force-limit"),
    row("simulate-workers-0", "simulate {grasps} --workers 0", "--workers"),
    row("simulate-seed-negative", "simulate {grasps} --seed -1", "--seed"),
    row("simulate-full-disk-h5", "simulate {grasps}", "g.h5", full_disk=True),
    row("simulate-protocol-unknown", "simulate {ds} --protocol bogus", "--protocol"),
    row("simulate-graspgen-json", "simulate {graspgen_scaled}", "graspgen_scaled.json"),
    row("simulate-force-limit-inf", "simulate {grasps} --force-limit inf", "--force-limit"),
    row("simulate-mesh-root-missing", "simulate {grasps} --mesh-root /nonexistent",
        "--mesh-root"),
]

#: Rows run only as a process, under a time and memory limit (``tests/test_bad_inputs.py``:
#: ``PROCESS_SECONDS``, ``PROCESS_MEMORY``): sizes that must be refused before any work.
PROCESS_ONLY_CASES: list[Case] = [
    row("sample-count-1e9", "sample {box} --count 1000000000", "--count"),
    row("sample-approach-angles-100000", "sample {box} --approach-angles 100000 --count 5",
        "--approach-angles"),
    row("sample-num-edges-100000", "sample {box} --num-edges 100000", "--num-edges"),
    row("sample-num-edges-5000", "sample {box} --count 5 --num-edges 5000", "--num-edges"),
    row("evaluate-num-edges-20000", "evaluate --num-edges 20000", "--num-edges"),
    row("generate-grasps-1e9", "generate {box} --out {out}/d --grasps-per-object 1000000000 "
        "--executor serial --no-progress", "--grasps-per-object"),
    row("view-count-1e9", "view {box} --count 1000000000 --save {out}/v.rrd", "--count"),
]
