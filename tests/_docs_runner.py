"""Run the code blocks of a markdown document in order, as a reader would (tests/test_docs.py).

A document's fenced blocks run top to bottom in one fresh folder: ``bash``/``sh`` blocks in
bash (``set -euo pipefail``, ``meshgrasp`` first on ``PATH``), ``python`` blocks in ONE
interpreter per document (names carry over from block to block). Other languages
(``json``, ...) are illustrations and do not run.

Markers, HTML comments on the line before a block (they render invisibly):

- ``<!-- docs-test: skip (REASON) -->``: the block does not run (it opens a viewer, needs a
  display, installs packages, or is too long for CI); the reason is required.
- ``<!-- docs-test: output of CMD -->`` before an output block: CMD (bash) runs there
  and its output is checked against the block, for output shown away from its command.

An output block (no language, or ``text``) right after a code block (only blank lines
between) is what that block prints, and is checked with :func:`output_mismatch`:

1. lines that start with ``seconds`` (timings) are left out on both sides;
2. runs of whitespace compare equal, and ``...`` in a shown line matches any text
   (paths, host names);
3. the shown lines must appear in the output in the same order; the output may have
   other lines between them (a document may show part of what a command prints).

In a Python block, an expression statement whose last line ends in a comment that starts
with ``True``, ``False`` or a number (``mg.epsilon_quality(W)  # 0.0574``) shows its value:
it must be that boolean, or round to that number at the decimals shown
(:func:`value_mismatch`).
"""

from __future__ import annotations

import ast
import io
import json
import os
import re
import subprocess
import sys
import tempfile
import tokenize
from dataclasses import dataclass
from pathlib import Path

SHELL = ("bash", "sh", "shell")
PYTHON = ("python", "py")
OUTPUT = ("", "text")
MARKER = re.compile(r"^<!--\s*docs-test:\s*(?P<what>skip|output of)\b\s*(?P<arg>.*?)\s*-->\s*$")
FENCE = re.compile(r"^```(?P<lang>[\w+-]*)\s*$")
#: lines of output that are not compared (rule 1)
UNCHECKED_PREFIXES = ("seconds",)
SHOWN_VALUE = re.compile(r"#\s*(?P<value>True|False|[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)(?![\w.])")


@dataclass
class Block:
    """One fenced block of a document.

    ``line`` is the 1-based line of its first code line; ``skip`` the reason given by a
    skip marker (None: it runs); ``command`` the CMD of an ``output of`` marker;
    ``expected`` the output block shown right after it (None: nothing is checked).
    """

    doc: str
    line: int
    lang: str
    code: str
    skip: str | None = None
    command: str | None = None
    expected: Block | None = None

    @property
    def name(self) -> str:
        return f"{self.doc}:{self.line}"

    @property
    def runs(self) -> bool:
        return self.skip is None and (self.lang in SHELL + PYTHON or self.command is not None)


def parse(text: str, doc: str) -> list[Block]:
    """The document's blocks in order; each output block hangs on the block it follows.

    Raises ``ValueError`` naming the line for a marker with no block under it, a skip
    with no reason, or an unclosed fence.
    """
    lines = text.splitlines()
    blocks: list[Block] = []
    marker: tuple[int, str, str] | None = None
    previous: Block | None = None  # the last block, while only blank lines follow it
    i = 0
    while i < len(lines):
        line = lines[i]
        m = MARKER.match(line.strip())
        fence = FENCE.match(line)
        if not m and re.match(r"<!--\s*docs-test", line.strip()):
            raise ValueError(f"{doc}:{i + 1}: unknown docs-test marker {line.strip()!r} "
                             "(skip (why), or output of CMD)")
        if m:
            if marker is not None:
                raise ValueError(f"{doc}:{marker[0]}: docs-test marker with no block under it")
            marker = (i + 1, m["what"], m["arg"])
            if m["what"] == "skip" and not re.fullmatch(r"\(.+\)", m["arg"]):
                raise ValueError(f"{doc}:{i + 1}: 'docs-test: skip' needs a reason: "
                                 "<!-- docs-test: skip (why) -->")
            if m["what"] == "output of" and not m["arg"]:
                raise ValueError(f"{doc}:{i + 1}: 'docs-test: output of' needs a command")
            previous = None
            i += 1
            continue
        if not fence:
            if line.strip():
                if marker is not None:
                    raise ValueError(f"{doc}:{marker[0]}: docs-test marker with no block "
                                     "under it")
                previous = None
            i += 1
            continue
        start = i + 1
        j = start
        while j < len(lines) and not re.match(r"^```\s*$", lines[j]):
            j += 1
        if j == len(lines):
            raise ValueError(f"{doc}:{i + 1}: the fence is never closed")
        block = Block(doc, start + 1, fence["lang"].lower(), "\n".join(lines[start:j]) + "\n")
        if marker is not None:
            if marker[1] == "skip":
                block.skip = marker[2][1:-1]
            elif block.lang in OUTPUT:
                block.command = marker[2]
                block.expected = Block(doc, block.line, block.lang, block.code)
            else:
                raise ValueError(f"{doc}:{marker[0]}: 'output of' goes before an output "
                                 "block")
            marker = None
        if block.lang in OUTPUT and block.command is None and previous is not None:
            previous.expected = block
            previous = None
        else:
            blocks.append(block)
            previous = block if block.lang not in OUTPUT else None
        i = j + 1
    if marker is not None:
        raise ValueError(f"{doc}:{marker[0]}: docs-test marker with no block under it")
    return blocks


def _comparable(text: str) -> list[str]:
    kept = (" ".join(line.split()) for line in text.splitlines())
    return [line for line in kept if line and not line.startswith(UNCHECKED_PREFIXES)]


def output_mismatch(expected: str, actual: str) -> str | None:
    """None when ``actual`` shows every checked line of ``expected`` (rules above), else
    a message naming the first shown line that does not come out and the output."""
    got = _comparable(actual)
    k = 0
    for want in _comparable(expected):
        pattern = re.compile(".*".join(re.escape(part) for part in want.split("...")))
        while k < len(got) and not pattern.fullmatch(got[k]):
            k += 1
        if k == len(got):
            shown = "\n".join(f"    {line}" for line in got) or "    (nothing)"
            return (f"the doc shows\n    {want}\nwhich does not come out (in order); "
                    f"it printed\n{shown}")
        k += 1
    return None


def shown_values(code: str) -> dict[int, str]:
    """Line (1-based, in ``code``) of each top-level expression statement -> the value its
    trailing comment shows (see the module docstring)."""
    comments = {tok.start[0]: tok.string
                for tok in tokenize.generate_tokens(io.StringIO(code).readline)
                if tok.type == tokenize.COMMENT}
    shown = {}
    for node in ast.parse(code).body:
        m = SHOWN_VALUE.match(comments.get(node.end_lineno or 0, ""))
        if isinstance(node, ast.Expr) and m:
            shown[node.lineno] = m["value"]
    return shown


def value_mismatch(shown: str, value: object) -> str | None:
    """None when ``value`` is what the comment shows: the same boolean, or a number that
    rounds to ``shown`` at its decimals (0.0574: within 0.00005)."""
    if shown in ("True", "False"):
        ok = isinstance(value, bool) and value == (shown == "True")
    elif isinstance(value, bool) or not isinstance(value, int | float):
        ok = False
    else:
        mantissa = shown.lower().split("e")[0]
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        exponent = int(shown.lower().split("e")[1]) if "e" in shown.lower() else 0
        ok = abs(value - float(shown)) <= 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9)
    return None if ok else f"shows {shown}, the value is {value!r}"


_DRIVER = r"""
import ast, contextlib, io, json, sys, traceback
namespace = {"__name__": "__main__"}
reply = sys.stdout
def plain(value):
    if hasattr(value, "item") and getattr(value, "size", 0) == 1:
        value = value.item()  # a numpy scalar or one-element array
    return value if isinstance(value, (bool, int, float)) else repr(value)

for request in sys.stdin:
    block = json.loads(request)
    printed = io.StringIO()
    result = {"ok": True, "values": {}}
    shown = {int(k): v for k, v in block["shown"].items()}
    try:
        tree = ast.parse("\n" * (block["line"] - 1) + block["code"], block["doc"])
        with contextlib.redirect_stdout(printed):
            for node in tree.body:
                if node.lineno - block["line"] + 1 in shown:
                    expr = compile(ast.Expression(node.value), block["doc"], "eval")
                    result["values"][node.lineno] = plain(eval(expr, namespace))
                else:
                    exec(compile(ast.Module([node], []), block["doc"], "exec"), namespace)
    except BaseException:
        result = {"ok": False, "error": traceback.format_exc()}
    result["stdout"] = printed.getvalue()
    reply.write(json.dumps(result) + "\n")
    reply.flush()
"""


class DocRun:
    """A document's folder, its environment and its one Python interpreter."""

    def __init__(self, folder: Path, bin_dir: Path, timeout: float):
        self.folder = folder
        self.timeout = timeout
        env = {k: v for k, v in os.environ.items()
               if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYTHONPATH")}
        env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
        env["MPLBACKEND"] = "Agg"
        self.env = env
        self._python: subprocess.Popen[str] | None = None
        self._stderr = tempfile.TemporaryFile("w+")  # the interpreter's, for a crash

    def shell(self, code: str) -> tuple[bool, str]:
        """Run bash code; (succeeded, stdout and stderr together)."""
        try:
            proc = subprocess.run(["bash", "-c", "set -euo pipefail\n" + code],
                                  cwd=self.folder, env=self.env, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  timeout=self.timeout)
        except subprocess.TimeoutExpired as e:
            out = e.stdout if isinstance(e.stdout, str) else (e.stdout or b"").decode()
            return False, f"{out}\n(stopped after {self.timeout:.0f} s)"
        return proc.returncode == 0, proc.stdout

    def python(self, block: Block) -> tuple[bool, str, dict[int, object]]:
        """Run a Python block in the document's interpreter; (succeeded, what it printed
        or the traceback, the values of the lines that show one, by document line)."""
        if self._python is None:
            self._python = subprocess.Popen(
                [sys.executable, "-c", _DRIVER], cwd=self.folder, env=self.env, text=True,
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr)
        assert self._python.stdin is not None and self._python.stdout is not None
        self._python.stdin.write(json.dumps(
            {"doc": block.doc, "line": block.line, "code": block.code,
             "shown": shown_values(block.code)}) + "\n")
        self._python.stdin.flush()
        reply = self._python.stdout.readline()
        if not reply:
            self._python.wait()
            self._stderr.seek(0)
            return False, "the interpreter died:\n" + self._stderr.read()[-4000:], {}
        result = json.loads(reply)
        if result["ok"]:
            return True, result["stdout"], {int(k): v for k, v in result["values"].items()}
        return False, result["stdout"] + result["error"], {}

    def close(self) -> None:
        if self._python is not None:
            assert self._python.stdin is not None and self._python.stdout is not None
            self._python.stdin.close()
            try:
                self._python.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self._python.kill()
                self._python.wait()
            self._python.stdout.close()
            self._python = None
        self._stderr.close()


def run_document(path: Path, folder: Path, bin_dir: Path, timeout: float = 300.0
                 ) -> list[str]:
    """Run ``path``'s blocks in order in ``folder``; the problems found, one message per
    block (empty: every block ran and printed what the document shows). A failing block
    stops the run (later blocks depend on it)."""
    blocks = parse(path.read_text(), path.name)
    run = DocRun(folder, bin_dir, timeout)
    problems: list[str] = []
    try:
        for block in blocks:
            if not block.runs:
                continue
            values: dict[int, object] = {}
            if block.command is not None:
                ok, out = run.shell(block.command)
            elif block.lang in SHELL:
                ok, out = run.shell(block.code)
            else:
                ok, out, values = run.python(block)
            if not ok:
                problems.append(f"{block.name} ({block.lang or 'output'}) failed:\n"
                                f"{block.command or block.code}\n{out[-6000:]}")
                break
            shown = shown_values(block.code) if block.lang in PYTHON else {}
            for line, value in values.items():
                wrong = value_mismatch(shown[line - block.line + 1], value)
                if wrong:
                    problems.append(f"{block.doc}:{line}: {wrong}")
            if block.expected is not None:
                wrong = output_mismatch(block.expected.code, out)
                if wrong:
                    problems.append(f"{block.expected.name}: output of {block.name}: {wrong}")
    finally:
        run.close()
    return problems
