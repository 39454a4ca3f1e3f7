"""The command line's shared options: declared once, one name per concept (issue 20)."""

from __future__ import annotations

import argparse
import inspect

import pytest

from meshgrasp import cli
from meshgrasp.cli import COMMANDS, cli_words
from meshgrasp.commands import _options

pytestmark = pytest.mark.usefixtures("one_parser")  # cli.build_parser() builds once


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: sub.choices[name] for name in COMMANDS}


def _visible(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """option string -> action, the hidden old spellings left out."""
    return {o: a for a in parser._actions if a.help != argparse.SUPPRESS
            for o in a.option_strings if o.startswith("--")}


def test_each_shared_option_has_one_default_type_help_and_choices_in_every_command():
    seen: dict[str, list[str]] = {}
    declared: dict[str, tuple] = {}
    for command, parser in _subparsers().items():
        for option, action in _visible(parser).items():
            if option not in _options.SHARED or (command, option) in _options.OWN_MEANING:
                continue
            seen.setdefault(option, []).append(command)
            this = (action.default, action.type, action.help, action.choices, action.nargs)
            assert declared.setdefault(option, this) == this, (command, option)
            assert action.help == _options.SHARED[option]["help"], (command, option)
    # the options that several commands take are all among them
    assert {o for o, c in seen.items() if len(c) > 1} >= {
        "--friction", "--torsion", "--num-edges", "--gripper", "--scale", "--mesh-root",
        "--seed", "--workers", "--count", "--rrd", "--protocol", "--hull"}


def test_an_option_of_two_commands_is_shared_or_has_its_difference_documented():
    commands: dict[str, set[str]] = {}
    for command, parser in _subparsers().items():
        for option in _visible(parser):
            commands.setdefault(option, set()).add(command)
    several = {o for o, c in commands.items() if len(c) > 1} - {"--help", "--verbose"}
    assert several - set(_options.SHARED) - set(_options.NOT_SHARED) == set()
    assert set(_options.NOT_SHARED) <= several  # no stale exception


def test_choices_are_the_library_constants():
    from meshgrasp.dataset.executors import EXECUTORS
    from meshgrasp.dataset.options import SAMPLERS
    from meshgrasp.physics.protocols import PROTOCOLS

    parsers = _subparsers()
    generate = _visible(parsers["generate"])
    assert tuple(generate["--sampler"].choices) == SAMPLERS
    assert tuple(generate["--executor"].choices) == EXECUTORS
    assert tuple(generate["--protocol"].choices) == PROTOCOLS
    assert tuple(_visible(parsers["simulate"])["--protocol"].choices) == PROTOCOLS


def test_fallbacks_are_the_library_defaults():
    from meshgrasp.dataset import GenerateOptions
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    defaults = inspect.signature(sample_antipodal_grasps).parameters
    for name in ("friction", "num_edges", "approach_angles"):
        assert _options.FALLBACKS[name] == defaults[name].default, name
    assert _options.FALLBACKS["friction"] == GenerateOptions().friction


def test_fill_fallbacks_fills_only_what_was_not_given():
    args = argparse.Namespace(friction=None, scale=0.001)
    _options.fill_fallbacks(args, "friction", "scale")
    assert (args.friction, args.scale) == (0.5, 0.001)


@pytest.mark.parametrize("old", ["--grasps-per-object", "--count"])
def test_generate_count_and_its_old_spelling_parse_alike(old):
    args = cli.build_parser().parse_args(["generate", "a.obj", "--out", "o", old, "7"])
    assert args.grasps_per_object == 7


@pytest.mark.parametrize("spelling", ["--save", "--rrd"])
def test_view_rrd_and_its_old_spelling_parse_alike(spelling):
    args = cli.build_parser().parse_args(["view", "m.obj", spelling, "m.rrd"])
    assert str(args.save) == "m.rrd"


def test_view_old_save_spelling_still_excludes_spawn(capsys):
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["view", "m.obj", "--save", "m.rrd", "--spawn"])
    assert "not allowed" in capsys.readouterr().err


def test_old_spellings_are_hidden_from_help():
    parsers = _subparsers()
    generate_help = parsers["generate"].format_help()
    view_help = parsers["view"].format_help()
    assert "--grasps-per-object" not in generate_help and "--count N" in generate_help
    assert "--save" not in view_help and "--rrd FILE.rrd" in view_help


def test_default_count_is_one_value_in_sample_view_and_generate():
    for command, dest in (("sample", "count"), ("view", "count"),
                          ("generate", "grasps_per_object")):
        argv = [command, "x", *(["--out", "o"] if command == "generate" else [])]
        assert getattr(cli.build_parser().parse_args(argv), dest) == _options.DEFAULT_COUNT


@pytest.mark.parametrize("spelling", ["--count", "--grasps-per-object"])
def test_library_messages_name_the_option_as_typed(spelling):
    parser = _subparsers()["generate"]
    args = cli.build_parser().parse_args(["generate", "a.obj", "--out", "o", spelling, "0"])
    message = cli_words("grasps_per_object must be >= 1, got 0", parser, args)
    assert message == f"{spelling} must be >= 1, got 0"


@pytest.mark.parametrize("spelling", ["--rrd", "--save"])
def test_view_messages_name_the_recording_option_as_typed(spelling):
    view = _subparsers()["view"]
    args = cli.build_parser().parse_args(["view", "m.obj", spelling, "m.txt"])
    assert cli_words("save must name an .rrd file", view, args) == (
        f"{spelling} must name an .rrd file")


def test_add_refuses_an_option_that_is_not_shared():
    with pytest.raises(ValueError, match="option: '--nope' is not a shared option"):
        _options.add(argparse.ArgumentParser(), "--nope")


def test_add_adds_several_options_in_order_with_their_old_spellings():
    parser = argparse.ArgumentParser()
    actions = _options.add(parser, "--count", "--friction", "--rrd")
    assert [a.option_strings for a in actions] == [["--count"], ["--friction"], ["--rrd"]]
    args = parser.parse_args(["--grasps-per-object", "7", "--save", "x.rrd"])
    assert (args.count, args.friction, str(args.rrd)) == (7, None, "x.rrd")


@pytest.mark.parametrize(("options", "dest", "message"), [
    ((), None, "options: name at least one shared option"),
    (("--count", "--seed"), "n", "dest: 'n' names one option's attribute, got 2 options"),
    (("--seed", "--nope"), None, "option: '--nope' is not a shared option"),
])
def test_add_refuses_no_option_a_dest_for_several_and_adds_nothing_then(options, dest,
                                                                        message):
    parser = argparse.ArgumentParser()
    with pytest.raises(ValueError, match=message):
        _options.add(parser, *options, dest=dest)
    assert _visible(parser) == {"--help": parser._actions[0]}


def test_sample_and_generate_take_every_sampling_option():
    parsers = _subparsers()
    for command in ("sample", "generate"):
        assert set(_options.SAMPLING) <= set(_visible(parsers[command])), command


@pytest.mark.parametrize("command", [
    "generate {box} --out {tmp}/d", "evaluate --poses {poses}", "view {poses} --save {tmp}/v.rrd",
    "simulate {tmp}/grasps.h5"])
def test_every_command_refuses_a_missing_mesh_root_in_the_same_words(command, box_file,
                                                                     tmp_path, capsys):
    import numpy as np

    from meshgrasp.cli import main

    poses = tmp_path / "p.npy"
    np.save(poses, np.eye(4)[None])
    missing = tmp_path / "nonexistent"
    argv = command.format(box=box_file, tmp=tmp_path, poses=poses).split()
    assert main([*argv, "--mesh-root", str(missing)]) == 2
    assert capsys.readouterr().err.endswith(f"error: --mesh-root: no such folder: {missing}\n")
