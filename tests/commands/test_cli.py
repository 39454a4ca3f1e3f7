"""The command line: help for every command, the evaluate command, clear errors."""

import argparse
import json
import subprocess
import sys

import pytest

from meshgrasp.cli import COMMANDS, main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


@pytest.mark.parametrize("name", COMMANDS)
def test_every_command_has_help(name, capsys):
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    assert len(capsys.readouterr().out) > 200


#: numeric options with nothing to default to: an action, not a setting
_NO_DEFAULT = {("view", "--replay")}


def test_every_numeric_option_says_its_default(cli_parser):
    commands = next(a for a in cli_parser._actions
                    if isinstance(a, argparse._SubParsersAction)).choices
    silent = [f"{name} {action.option_strings[-1]}" for name, command in commands.items()
              for action in command._actions
              if action.type in (int, float) and action.help != argparse.SUPPRESS
              and "default" not in (action.help or "")
              and (name, action.option_strings[-1]) not in _NO_DEFAULT]
    assert silent == []


def test_simulate_help_names_each_presets_force_limit(cli_parser):
    from meshgrasp.gripper.parallel_jaw import PRESETS, preset

    simulate = next(a for a in cli_parser._actions
                    if isinstance(a, argparse._SubParsersAction)).choices["simulate"]
    text = simulate._option_string_actions["--force-limit"].help
    for name in PRESETS:
        assert f"{preset(name).force_limit:g} for {name}" in text


def test_no_message_or_help_names_a_hidden_alias():
    """The old spellings parse (ALIASES) but are not what the library tells a user to type."""
    import io
    import pathlib
    import re
    import tokenize

    from meshgrasp.commands._options import ALIASES

    own = {"commands/scene.py": "--grasps-per-object"}  # scene's own option, not an alias
    package = pathlib.Path(main.__code__.co_filename).parent
    named = []
    for path in sorted(package.rglob("*.py")):
        if path.name == "_options.py":
            continue  # where the aliases are declared
        where = path.relative_to(package).as_posix()
        hidden = re.compile("|".join(rf"{a}(?![\w-])" for aliases in ALIASES.values()
                                     for a in aliases if own.get(where) != a))
        tokens = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
        named += [f"{where}:{tok.start[0]}: {tok.string[:60]}"
                  for tok in tokens if tok.type == tokenize.STRING and hidden.search(tok.string)]
    assert named == []


@pytest.mark.parametrize("extra", [[], ["--object", "box"], ["--sheet", "{out}/s.png"]],
                         ids=["dataset", "object", "sheet"])
def test_view_of_a_folder_of_meshes_says_how_to_make_a_dataset(extra, box_file, tmp_path,
                                                               capsys):
    folder = box_file.parent  # meshes only: no manifest.json, no grasp files
    argv = ["view", str(folder), *(a.format(out=tmp_path) for a in extra)]
    assert main([*argv, "--rrd", str(tmp_path / "v.rrd")] if not extra else argv) == 2
    err = capsys.readouterr().err
    assert "has no finished objects: it holds no manifest.json" in err
    assert f"meshgrasp generate {folder} --out DIR" in err


@pytest.mark.slow
def test_python_dash_m_runs_the_cli():
    out = subprocess.run([sys.executable, "-m", "meshgrasp", "--version"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.startswith("meshgrasp ")


def test_ctrl_c_while_the_parsers_are_built_is_one_line(monkeypatch, capsys):
    # a cold start spends its first second importing the commands' option modules
    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr("meshgrasp.cli.build_parser", interrupted)
    assert main(["evaluate"]) == 130
    assert capsys.readouterr().err == "meshgrasp: interrupted\n"


def test_evaluate_bundled_example_is_force_closure(capsys):
    assert main(["evaluate", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["force_closure"] is True
    assert result["force_closure_exact_cones"] is True
    assert result["epsilon"] > 0


def test_evaluate_without_friction_is_not_closure(capsys):
    # three frictionless contacts can never close a spatial body (seven are needed)
    assert main(["evaluate", "--json", "--friction", "0"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["force_closure"] is False and result["epsilon"] == 0.0
    assert result["signed_epsilon"] <= 0.0


def test_evaluate_reports_bad_parameter_in_one_line(tmp_path, capsys):
    grasp = tmp_path / "g.json"
    grasp.write_text(json.dumps({"points": [[0, 0, 0]], "normals": [[0, 0, 1]],
                                 "friction": -1}))
    assert main(["evaluate", str(grasp)]) == 2
    err = capsys.readouterr().err
    assert "friction" in err and "Traceback" not in err
    assert "--friction" not in err  # the file's friction, not the option's


def test_evaluate_missing_file_is_a_clear_error(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "nope.json")]) == 2
    assert "no such grasp file" in capsys.readouterr().err


def test_evaluate_of_a_mesh_says_where_a_mesh_goes(box_file, capsys):
    assert main(["evaluate", str(box_file)]) == 2
    assert capsys.readouterr().err.endswith(
        "; a mesh goes with --mesh MESH beside --poses FILE, or sample grasps on it: "
        f"meshgrasp sample {box_file}\n")


@pytest.fixture(scope="module")
def mesh(box_file):
    return str(box_file)


FRICTION_ANTIPODAL = "--friction must be finite and > 0, got "


@pytest.mark.parametrize("args, message", [
    (["sample", "MESH", "--friction", "-1"], FRICTION_ANTIPODAL + "-1.0"),
    (["sample", "MESH", "--friction", "0"], FRICTION_ANTIPODAL + "0.0"),
    (["generate", "MESH", "--friction", "-1"], FRICTION_ANTIPODAL + "-1.0"),
    (["generate", "MESH", "--friction", "0"], FRICTION_ANTIPODAL + "0.0"),
    (["view", "MESH", "--friction", "-1"], FRICTION_ANTIPODAL + "-1.0"),
    (["evaluate", "--friction", "-1"], "--friction must be finite and >= 0, got -1.0"),
    (["generate", "MESH", "--sampler", "contacts", "--friction", "-1"],
     "--friction must be finite and >= 0, got -1.0"),
    (["generate", "MESH", "--sampler", "contacts", "--friction", "0"],
     "--contacts must be >= 7 for frictionless contacts (--friction 0): fewer can never "
     "be in form closure, got 3"),
    (["sample", "MESH", "--count", "0"], "--count must be >= 1, got 0"),
    (["view", "MESH", "--count", "0"], "--count must be >= 1, got 0"),
    (["generate", "MESH", "--count", "0"], "--count must be >= 1, got 0"),
    # the old spelling, a hidden alias, is named as typed
    (["generate", "MESH", "--grasps-per-object", "0"],
     "--grasps-per-object must be >= 1, got 0"),
    (["sample", "MESH", "--num-edges", "2"], "--num-edges must be >= 3, got 2"),
    (["sample", "MESH", "--approach-angles", "0"], "--approach-angles must be >= 1, got 0"),
    (["evaluate", "--num-edges", "2"], "--num-edges must be >= 3, got 2"),
    (["sample", "MESH", "--scale", "0"], "--scale must be finite and > 0, got 0.0"),
    (["generate", "MESH", "--scale", "0"], "--scale must be finite and > 0, got 0.0"),
    (["view", "MESH", "--scale", "0"], "--scale must be finite and > 0, got 0.0"),
    (["generate", "MESH", "--workers", "0"], "--workers must be >= 1, got 0"),
    (["sample", "MESH", "--seed", "-1"], "--seed must be >= 0, got -1"),
    (["view", "MESH", "--max-grasps", "-1"], "--max-grasps must be >= 0, got -1"),
    (["generate", "MESH", "--scheduler", "tcp://127.0.0.1:1"],
     "--scheduler is only used with --executor dask"),
    (["sample", "MESH", "--gripper", "pandas"],
     "--gripper must be a preset (panda, robotiq-2f85, robotiq-2f140), a JSON object or a "
     "JSON file, got 'pandas' (did you mean 'panda'?)"),
    (["sample", "MESH", "--gripper", '{"max_widht": 0.05}'],
     "unknown gripper parameters: 'max_widht' (did you mean 'max_width'?); known: "),
])
def test_bad_values_are_one_line_naming_the_parameter_and_value(mesh, tmp_path, capsys, args,
                                                                message):
    out = tmp_path / "data"
    argv = [mesh if a == "MESH" else a for a in args]
    if args[0] == "generate":
        argv += ["--out", str(out), "--executor", "serial", "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    if message.endswith(": "):  # a list follows
        assert err.startswith(f"meshgrasp {args[0]}: error: {message}") and err.count("\n") == 1
    else:
        assert err == f"meshgrasp {args[0]}: error: {message}\n"
    assert not out.exists()  # generate refused before any work


def _options(parser):
    # hidden old spellings (help SUPPRESS) share their option's placeholder
    return [a for a in parser._actions
            if a.option_strings and a.nargs != 0 and a.help != argparse.SUPPRESS]


@pytest.mark.parametrize("name", COMMANDS)
def test_help_placeholders_name_one_thing_each(name):
    from meshgrasp.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command").choices[name]
    metavars = [a.metavar or a.dest.upper() for a in _options(sub)]
    assert len(metavars) == len(set(metavars)), sorted(metavars)


def test_export_help_examples_say_what_they_need(capsys):
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    text = capsys.readouterr().out
    assert "import pyarrow.parquet" in text  # pyarrow: what export itself needs
    lines = text.splitlines()
    pandas_line = next(i for i, ln in enumerate(lines) if "import pandas" in ln)
    assert "need pandas" in lines[pandas_line - 1] and "not meshgrasp dependencies" in \
        lines[pandas_line - 1]


def test_generate_says_to_pass_the_option_not_a_python_keyword(mesh, tmp_path, capsys):
    argv = ["generate", mesh, "--out", str(tmp_path / "d"), "--executor", "serial",
            "--no-progress", "--count"]
    assert main([*argv, "2"]) == 0
    capsys.readouterr()
    assert main([*argv, "3"]) == 2
    err = capsys.readouterr().err
    assert "(--count: 2 -> 3); pass --overwrite to regenerate it" in err, err
    assert "=True" not in err and "grasps_per_object" not in err


def test_the_readme_states_every_exit_status_the_commands_use():
    import pathlib
    import re

    from meshgrasp.termination import EXIT_SIGINT, EXIT_SIGTERM

    readme = (pathlib.Path(__file__).parents[2] / "README.md").read_text()
    section = readme.split("## Exit codes", 1)[1].split("\n## ", 1)[0]
    stated = {int(code) for row in re.findall(r"^\| ([\d, ]+) \|", section, re.M)
              for code in row.split(",")}
    assert stated == {0, 1, 2, 3, EXIT_SIGINT, EXIT_SIGTERM}


@pytest.mark.slow  # a subprocess through a real pipe
def test_a_closed_pipe_is_not_reported_as_bad_input():
    """`meshgrasp evaluate | head -c 1`: the reader leaves early; the command exits 0
    without an error line (it used to say 'error: Broken pipe' and exit 2)."""
    code = ("import sys, meshgrasp.cli as c\n"
            "class Closed:\n"
            "    def write(self, s): raise BrokenPipeError(32, 'Broken pipe')\n"
            "    def flush(self): pass\n"
            "    def fileno(self): return sys.__stdout__.fileno()\n"
            "sys.stdout = Closed()\n"
            "sys.exit(c.main(['evaluate']))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0
    assert "error" not in done.stderr


@pytest.mark.parametrize("argv, level", [(["-v", "evaluate"], 1), (["evaluate", "-v"], 1),
                                         (["evaluate", "-vv"], 2), (["evaluate"], 0)])
def test_verbose_is_taken_before_or_after_the_command(argv, level):
    from meshgrasp.cli import build_parser

    assert build_parser().parse_args(argv).verbose == level


class _ClosedPipe:
    """A stdout whose reader went away: every write fails (an unbuffered pipe), or only
    the flush does (a block-buffered one, where the error shows at the flush)."""

    def __init__(self, fails_at: str):
        self.fails_at, self.buffered, self.flushes = fails_at, [], 0

    def write(self, text):
        if self.fails_at == "write":
            raise BrokenPipeError(32, "Broken pipe")
        self.buffered.append(text)
        return len(text)

    def flush(self):
        self.flushes += 1
        if self.buffered:
            raise BrokenPipeError(32, "Broken pipe")


@pytest.mark.parametrize("fails_at", ["write", "flush"])
def test_a_command_that_failed_exits_non_zero_when_stdout_is_closed(tmp_path, capsys,
                                                                     monkeypatch, fails_at):
    import trimesh

    from meshgrasp.formats.graspfile import read_grasp_file

    big = tmp_path / "big.obj"  # wider than the gripper opens: no grasps, exit 3
    trimesh.creation.box(extents=[0.3, 0.3, 0.3]).export(big)
    out = tmp_path / "big.h5"
    closed = _ClosedPipe(fails_at)
    monkeypatch.setattr(sys, "stdout", closed)
    assert main(["sample", str(big), "--count", "5", "--out", str(out)]) == 3
    assert sys.stdout is closed  # restored after the command
    # flushed by main, not left to fail in the interpreter's exit flush (status 120)
    assert closed.flushes or fails_at == "write"
    err = capsys.readouterr().err
    assert "no grasps found on big (exit status 3)" in err and "error" not in err
    assert len(read_grasp_file(out).grasps) == 0  # the command ran to its end


@pytest.mark.parametrize("fails_at", ["write", "flush"])
def test_a_command_that_succeeded_exits_0_when_stdout_is_closed(capsys, monkeypatch,
                                                                 fails_at):
    closed = _ClosedPipe(fails_at)
    monkeypatch.setattr(sys, "stdout", closed)
    assert main(["evaluate"]) == 0
    assert sys.stdout is closed
    assert closed.flushes or fails_at == "write"
    assert capsys.readouterr().err == ""


def test_a_broken_pipe_that_is_not_stdout_is_an_error(monkeypatch, capsys, one_parser):
    from meshgrasp import cli
    from meshgrasp.commands import evaluate

    def lost_connection(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(evaluate, "run", lost_connection)
    monkeypatch.setattr(cli, "build_parser", one_parser)  # a parser that holds it
    assert main(["evaluate"]) == 2
    assert capsys.readouterr().err == "meshgrasp evaluate: error: [Errno 32] Broken pipe\n"
