"""The command line: help for every command, the evaluate command, clear errors."""

import json
import subprocess
import sys

import pytest

from meshgrasp.cli import COMMANDS, main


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


def test_python_dash_m_runs_the_cli():
    out = subprocess.run([sys.executable, "-m", "meshgrasp", "--version"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.startswith("meshgrasp ")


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


def test_evaluate_missing_file_is_a_clear_error(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "nope.json")]) == 2
    assert "no such grasp file" in capsys.readouterr().err
