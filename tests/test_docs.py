"""The docs run: every shell and Python block of README.md and docs/*.md, in order, each
document in a fresh folder, and what they print is what the docs show
(tests/_docs_runner.py states the rules and the markers)."""

import argparse
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _docs_runner import (
    SHELL,
    Block,
    output_mismatch,
    parse,
    run_document,
    shown_values,
    value_mismatch,
)

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: languages shown but not run: data formats
ILLUSTRATIONS = ("json",)


def _blocks(path: Path) -> list[Block]:
    return parse(path.read_text(), path.name)


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_code_block_runs_or_says_why_not(path):
    for block in _blocks(path):
        assert block.lang in (*SHELL, "python", "", "text", *ILLUSTRATIONS), block.name
        if block.skip is not None:
            assert len(block.skip) > 5, f"{block.name}: say why it is skipped"


#: every block that does not run in CI, by document and reason: a new one is added here
SKIPPED = [
    ("README.md", "installs into a new virtualenv and runs the whole suite: CI does both"),
    ("README.md", "installs the bench and objectsets extras; the benchmarks run for minutes"),
    ("physics.md", "needs ACRONYM's grasp files and ShapeNet meshes, not in this repository"),
    ("viewing.md", "opens a viewer window, needs a display or a running viewer"),
    ("viewing.md", "installs a system package; the headless viewer renders for seconds"),
]


def test_the_skipped_blocks_are_the_listed_few():
    skipped = [(b.doc, b.skip) for path in DOCS for b in _blocks(path) if b.skip is not None]
    assert skipped == SKIPPED


def test_output_block_after_a_code_block_is_its_output():
    text = ("```bash\necho 1\n```\n\n```\n1\n```\n\nprose\n\n```\nalone\n```\n\n"
            "<!-- docs-test: skip (opens a viewer) -->\n```bash\nrerun\n```\n\n"
            "<!-- docs-test: output of echo 2 -->\n```text\n2\n```\n")
    echo, alone, viewer, output_of = parse(text, "t.md")
    assert echo.expected is not None and echo.expected.code == "1\n" and echo.runs
    assert alone.lang == "" and alone.expected is None and not alone.runs
    assert viewer.skip == "opens a viewer" and not viewer.runs and viewer.line == 17
    assert output_of.command == "echo 2" and output_of.runs
    assert output_of.expected is not None and output_of.expected.code == "2\n"


@pytest.mark.parametrize("text, message", [
    ("<!-- docs-test: skip -->\n```bash\nrerun\n```\n", "needs a reason"),
    ("<!-- docs-test: skip (why) -->\n\nprose\n```bash\nx\n```\n", "no block under it"),
    ("<!-- docs-test: skip (why) -->\n", "no block under it"),
    ("<!-- docs-test: output of echo 1 -->\n```bash\necho 1\n```\n", "before an output"),
    ("```bash\necho 1\n", "never closed"),
    ("<!-- docs-test: skipp (why) -->\n```bash\nx\n```\n", "unknown docs-test marker"),
])
def test_bad_markers_are_refused_naming_the_line(text, message):
    with pytest.raises(ValueError, match=rf"t\.md:1: .*{message}|{message}"):
        parse(text, "t.md")


def test_output_rule_skips_timings_matches_ellipsis_and_keeps_order():
    shown = "a  1 2\nseconds load 0.5\nwrote .../x.h5\nc 3\n"
    assert output_mismatch(shown, "a 1   2\nb\nwrote /tmp/q/x.h5\nc 3\nseconds 9\n") is None
    assert "c 3" in output_mismatch(shown, "a 1 2\nwrote /x.h5\nc 4\n")
    assert "a 1 2" in output_mismatch(shown, "c 3\nwrote /x.h5\na 1 2\n")  # order
    assert output_mismatch(shown, "a 1 2\nwrote /x.h5\nc 3 \n") is None


def test_a_comment_shows_the_value_of_its_expression_statement():
    code = ("x = 1  # 2\nf(x)        # True   (a note)\ng(1,\n  2)  # -0.0574 (why)\n"
            "h()  # (10, 4, 4)\nk()  # 3 cones\n")
    assert shown_values(code) == {2: "True", 3: "-0.0574", 6: "3"}
    assert value_mismatch("0.0574", 0.05741) is None
    assert value_mismatch("0.0574", 0.05746) is not None
    assert value_mismatch("True", True) is None and value_mismatch("True", 1) is not None
    assert value_mismatch("3", 3.4) is None and value_mismatch("3", "3") is not None
    assert value_mismatch("1e-3", 0.00104) is None and value_mismatch("1e-3", 0.0016)


@pytest.mark.parametrize("code, problem", [
    ("x = 0.25\nx   # 0.25\nx > 1  # True\n", "t.md:4: shows True, the value is False"),
    # NumPy's scalars: slow, as NumPy's import in the block's process is most of their time
    pytest.param("import numpy as np\nnp.float64(0.25)   # 0.25\nnp.bool_(True)  # False\n",
                 "t.md:4: shows False, the value is True", marks=pytest.mark.slow),
], ids=["python", "numpy"])
def test_runner_checks_shown_values(tmp_path, code, problem):
    doc = tmp_path / "t.md"
    doc.write_text(f"```python\n{code}print('after')\n```\n\n```\nafter\n```\n")
    folder = tmp_path / "run"
    folder.mkdir()
    problems = run_document(doc, folder, Path(sys.executable).parent, timeout=60)
    assert problems == [problem]


def test_runner_reports_a_failing_block_and_a_wrong_number(tmp_path):
    doc = tmp_path / "t.md"
    doc.write_text("```python\nx = 2\n```\n\n```python\nprint(x + 1)\n```\n\n```\n4\n```\n"
                   "\n```bash\nfalse\necho never\n```\n")
    folder = tmp_path / "run"
    folder.mkdir()
    problems = run_document(doc, folder, Path(sys.executable).parent, timeout=60)
    assert len(problems) == 2
    assert problems[0].startswith("t.md:10: output of t.md:6") and "\n    3" in problems[0]
    assert problems[1].startswith("t.md:14 (bash) failed")


def _invocations() -> list[tuple[str, str, list[str]]]:
    """Each ``meshgrasp COMMAND ARGS`` the docs show, in their shell blocks and inline code,
    as (where, COMMAND, ARGS up to the next ``&&``, ``|``, ``;`` or redirection)."""
    from meshgrasp.cli import COMMANDS

    found = []
    for path in DOCS:
        text = path.read_text()
        chunks = [(b.name, b.code) for b in _blocks(path) if b.lang in SHELL]
        chunks += [(path.name, code) for code in re.findall(r"`(meshgrasp [^`]+)`", text)]
        for where, code in chunks:
            for line in code.replace("\\\n", " ").splitlines():
                lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
                lexer.whitespace_split, lexer.commenters = True, "#"
                try:
                    words = list(lexer)
                except ValueError:  # an unclosed quote in prose: plain words
                    words = line.split()
                for i, word in enumerate(words[:-1]):
                    if word.endswith("meshgrasp") and words[i + 1] in COMMANDS:
                        rest = words[i + 2:]
                        stops = [k for k, w in enumerate(rest) if set(w) <= set("&|;<>")]
                        found.append((where, words[i + 1], rest[:min(stops, default=None)]))
    return found


def test_the_docs_use_only_the_options_each_command_lists(cli_parser):
    """No hidden alias (``--save``, ``--grasps-per-object`` but in ``scene``) and no option
    the command does not have: a newcomer copies what the docs show, then reads --help."""
    commands = next(a for a in cli_parser._actions
                    if isinstance(a, argparse._SubParsersAction)).choices
    invocations = _invocations()
    assert len(invocations) > 50
    bad = []
    for where, command, words in invocations:
        for option in (w.split("=", 1)[0] for w in words if w.startswith("--")):
            action = commands[command]._option_string_actions.get(option)
            if action is None or action.help == argparse.SUPPRESS:
                bad.append(f"{where}: meshgrasp {command} "
                           f"{'has no' if action is None else 'hides'} {option}")
    assert bad == []


def _anchors(path: Path) -> set[str]:
    """GitHub's anchors of a markdown file's headings: lower case, punctuation dropped,
    spaces as hyphens, a repeated heading numbered ``-1``, ``-2``, ...)."""
    seen: dict[str, int] = {}
    inside = False
    for line in path.read_text().splitlines():
        inside ^= line.startswith("```")
        heading = re.match(r"#+\s+(.*)$", line)
        if heading and not inside:
            slug = re.sub(r"[^\w\- ]", "", heading.group(1).replace("`", "").lower())
            slug = slug.strip().replace(" ", "-")
            seen[slug] = seen.get(slug, -1) + 1
    return {slug if i == 0 else f"{slug}-{i}" for slug, n in seen.items()
            for i in range(n + 1)}


def test_every_relative_link_and_anchor_resolves():
    bad, links = [], 0
    for path in DOCS:
        prose = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
        for target in re.findall(r"\]\(([^)\s]+)\)", prose):
            if re.match(r"[a-z+]+:", target):
                continue  # a web address
            links += 1
            file, _, anchor = target.partition("#")
            linked = (path.parent / file) if file else path
            if not linked.exists():
                bad.append(f"{path.name}: {target}: no such file")
            elif anchor and linked.suffix == ".md" and anchor not in _anchors(linked):
                bad.append(f"{path.name}: {target}: no such heading")
    assert links > 40
    assert bad == []


def _dotted_names() -> list[str]:
    """``meshgrasp.x.y`` names of the docs, and ``viz.x.y`` (after ``from meshgrasp import
    viz``) as ``meshgrasp.viz.x.y``; file names (``benchmarks/viz.py``) left out."""
    names: set[str] = set()
    for path in DOCS:
        text = path.read_text()
        names |= set(re.findall(r"\bmeshgrasp(?:\.[A-Za-z_]\w*)+", text))
        names |= {f"meshgrasp.{n}" for n in re.findall(r"(?<![\w./])viz(?:\.[A-Za-z_]\w*)+", text)
                  if not n.endswith(".py")}
    return sorted(names)


def test_every_documented_dotted_name_exists():
    """In this process (the quick run's check; a fresh interpreter's is below, slow)."""
    import functools

    import meshgrasp

    names = _dotted_names()
    assert "meshgrasp.dataset.load" in names
    assert "meshgrasp.formats.read_qualities" in names
    assert "meshgrasp.viz.sheet.contact_sheet" in names
    bad = []
    for name in names:
        try:
            functools.reduce(getattr, name.split(".")[1:], meshgrasp)
        except AttributeError as exc:
            bad.append(f"{name}: {exc}")
    assert bad == []


@pytest.mark.slow
def test_every_documented_dotted_name_resolves_after_a_plain_import():
    names = _dotted_names()
    code = ("import functools, sys, meshgrasp\n"
            "bad = []\n"
            "for name in sys.argv[1:]:\n"
            "    try:\n"
            "        functools.reduce(getattr, name.split('.')[1:], meshgrasp)\n"
            "    except Exception as e:  # AttributeError, or an import that fails\n"
            "        bad.append(f'{name}: {e}')\n"
            "print('\\n'.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", code, *names], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in DOCS if any(b.runs for b in _blocks(p))],
                         ids=lambda p: p.name)
def test_document_runs_in_order_and_prints_what_it_shows(path, tmp_path):
    shutil.copytree(ROOT / "assets", tmp_path / "assets")
    problems = run_document(path, tmp_path, Path(sys.executable).parent)
    assert not problems, "\n\n".join(problems)
