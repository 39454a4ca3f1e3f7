"""``meshgrasp evaluate --poses FILE --mesh MESH``: close the jaws, print the table."""

from __future__ import annotations

import argparse
import pathlib
import time
from typing import Any

from meshgrasp._strict_json import dumps as json_dumps


def _mesh_path(args: argparse.Namespace, object_file: str | None) -> pathlib.Path:
    """``--mesh``, else the file the poses name, found by
    :func:`meshgrasp.dataset.resolve_mesh` (under ``--mesh-root``, the pose file's dataset's
    mesh roots, beside the pose file, the working directory)."""
    if args.mesh is not None:
        if not args.mesh.is_file():
            raise FileNotFoundError(f"--mesh: no such file: {args.mesh}")
        return args.mesh
    if not object_file:
        raise ValueError("--mesh: give the object's mesh")
    from meshgrasp.dataset import resolve_mesh

    return resolve_mesh(object_file, args.poses, mesh_root=args.mesh_root)


def _rated(rate: float | None) -> bool:
    """Whether there was anything to rate: not NaN, nor the JSON summary's null."""
    return rate is not None and rate == rate


def _percent(rate: float | None) -> str:
    """``rate`` as a percentage, or ``no poses`` where there was nothing to rate."""
    return f"{100 * rate:.1f} %" if rate is not None and _rated(rate) else "no poses"


def _rates(positives: float | None, negatives: float | None) -> str:
    """The closure rates of the positive and the negative labels, saying ``no negatives``
    (``no positives``) for a file whose labels are all positive (negative), not NaN."""
    first = (f"closure of positives {_percent(positives)}" if _rated(positives)
             else "no positives")
    second = (("of negatives " if _rated(positives) else "closure of negatives ")
              + _percent(negatives)) if _rated(negatives) else "no negatives"
    return f"{first}, {second}"


def table(s: dict[str, Any]) -> str:
    """The human-readable table printed by ``meshgrasp evaluate --poses``."""
    n = max(s["poses"], 1)
    lines = [f"poses         {s['poses']} from {s['file']} ({s['format']})",
             f"object        {s['object']} ({s['faces']} faces, scale {s['scale']:g})",
             f"gripper       max width {s['max_width']:.4g} m, pad {s['pad']} "
             f"({s['pad_points']} points per finger)",
             f"open gripper  collides {s['collides']} ({100 * s['collides'] / n:.1f} %), "
             f"closes on nothing {s['no_contact']} ({100 * s['no_contact'] / n:.1f} %), "
             f"scored {s['scored']}"]
    mus = list(s["success_rate"])
    lines.append("friction      " + "".join(f"{mu:>8s}" for mu in mus))
    lines.append("success %     " + "".join(f"{100 * v:8.1f}"
                                            for v in s["success_rate"].values()))
    if "average_precision" in s:
        ap = s["average_precision"]
        lines.append("AP %          " + "".join(f"{100 * ap[mu]:8.1f}" for mu in mus)
                     + f"   mean AP {100 * ap['mean']:.1f} % (top {ap['top_k']}, by score)")
    eps = s.get("epsilon_closure")
    eps_text = (f", epsilon median {eps['median']:.4g} (min {eps['min']:.3g}, max "
                f"{eps['max']:.3g})" if eps else "")
    lines.append(f"at mu {s['friction']:g}      force closure {s['force_closure']} "
                 f"({100 * s['force_closure'] / n:.1f} %){eps_text}")
    if "labels" in s:
        lab = s["labels"]
        lines.append(f"labels        {lab['source']}: {lab['positive']} positive; closure "
                     f"agrees with the label on {_percent(lab['agreement'])} "
                     f"({_rates(lab['closure_of_positives'], lab['closure_of_negatives'])})")
    sec = s["seconds"]
    rate = s["poses"] / sec["evaluate"] if sec["evaluate"] > 0 else float("inf")
    lines.append("seconds       " + "  ".join(f"{k} {v:.3f}" for k, v in sec.items())
                 + f"  ({rate:.0f} poses/s)")
    if s.get("out"):
        lines.append(f"wrote         {s['out']}")
    return "\n".join(lines)


def run_poses(args: argparse.Namespace) -> int:
    """Evaluate the poses of ``args.poses`` on ``args.mesh``; print the table."""
    from meshgrasp._checks import check_folder, check_int, check_positive
    from meshgrasp.evaluate.poses import check_pose_options, evaluate_poses
    from meshgrasp.formats.posefiles import read_poses
    from meshgrasp.gripper.identity import check_same_gripper
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, gripper_from_spec
    from meshgrasp.mesh.objects import load_object

    top_k = check_int("top_k", args.top_k, minimum=1)
    if args.mesh_root is not None:
        check_folder("mesh_root", args.mesh_root)
    # the scoring options and the scale before the poses or the mesh are read
    friction, torsion, num_edges, _ = check_pose_options(
        friction=0.5 if args.friction is None else args.friction, torsion=args.torsion,
        num_edges=8 if args.num_edges is None else args.num_edges)
    if args.scale is not None:
        check_positive("scale", args.scale)
    if args.out is not None:  # before the work: a result that cannot be written is lost
        from meshgrasp.outputs import check_output_file, spec_file

        check_output_file("out", args.out, inputs={
            "--poses": args.poses, "--mesh": args.mesh, "--gripper": spec_file(args.gripper)})
    t0 = time.perf_counter()
    given = None if args.gripper is None else gripper_from_spec(args.gripper)
    # GraspNet arrays are placed with the given gripper (or the default); the other
    # formats may store their own gripper, used unless --gripper overrides it.
    pose_file = read_poses(args.poses, gripper=given, object_id=args.object_id)
    if given is not None:
        if pose_file.gripper:  # poses made for another hand place its TCP, not this one's
            check_same_gripper(ParallelJawGripper.from_dict(pose_file.gripper), given,
                               where=str(args.poses),
                               allow=bool(getattr(args, "other_gripper", False)))
        gripper = given
    elif pose_file.gripper:
        gripper = ParallelJawGripper.from_dict(pose_file.gripper)
    else:
        gripper = ParallelJawGripper()
    t1 = time.perf_counter()
    mesh = _mesh_path(args, pose_file.object_file)
    scale = args.scale if args.scale is not None else (pose_file.object_scale or 1.0)
    obj = load_object(mesh, scale=scale)
    t2 = time.perf_counter()
    result = evaluate_poses(obj, gripper, pose_file.poses, friction=friction,
                            torsion=torsion, num_edges=num_edges,
                            epsilon=not args.no_epsilon, pad=args.pad)
    t3 = time.perf_counter()
    s = result.summary(scores=pose_file.scores, labels=pose_file.labels,
                       label_name=pose_file.label_name, top_k=top_k)
    s.update(file=str(args.poses), format=pose_file.format, object=obj.name,
             faces=int(len(obj.mesh.faces)), scale=float(scale), mesh=str(mesh),
             max_width=gripper.max_width, pad=args.pad, pad_points=len(result.jaws.grid),
             seconds={"read": t1 - t0, "load": t2 - t1, "evaluate": t3 - t2})
    if args.out is not None:
        s["out"] = str(result.save(args.out))  # checked writable before the work
    if args.json:
        print(json_dumps(s, indent=2))
    else:
        print(table(s))
    return 0
