"""The ``meshgrasp`` command line: a thin layer over the library.

Each subcommand lives in its own module under :mod:`meshgrasp.commands` with two
functions, ``add_parser(subparsers)`` and ``run(args) -> int``. Command modules import
the heavy parts of the library inside ``run`` so that ``meshgrasp --help`` is instant.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import re
import signal
import sys
from collections.abc import Sequence
from typing import Any, TextIO

from meshgrasp import __version__
from meshgrasp.termination import EXIT_SIGINT, EXIT_SIGTERM, Terminated, command_signals

__all__ = ["COMMANDS", "DESCRIPTION", "build_parser", "cli_words", "main"]

COMMANDS = ("evaluate", "sample", "view", "generate", "export", "simulate", "scene")

DESCRIPTION = """\
Analytic grasp sampling and evaluation on triangle meshes.

Typical use:
  meshgrasp evaluate                         score the bundled example grasp
  meshgrasp sample assets/mug.obj            sample and score parallel-jaw grasps
  meshgrasp view assets/mug.obj --rrd mug.rrd
                                             look at them in rerun
  meshgrasp generate assets/ --out data/     a dataset over an object set
  meshgrasp export data/ --parquet all.parquet
                                             every grasp as one table

Run `meshgrasp COMMAND --help` for the options of each command.
"""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="meshgrasp", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"meshgrasp {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more log output (-v: info, -vv: debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"meshgrasp.commands.{name}")
        command_parser = module.add_parser(sub)
        command_parser.set_defaults(_run=module.run, _parser=command_parser)
        # -v after the command too (`meshgrasp view x.h5 -v`); SUPPRESS keeps one given
        # before the command when none follows it
        command_parser.add_argument("-v", "--verbose", action="count",
                                    default=argparse.SUPPRESS,
                                    help="more log output (-v: info, -vv: debug)")
    return parser


def cli_words(message: str, parser: argparse.ArgumentParser, args: argparse.Namespace,
              aliases: dict[str, str] | None = None) -> str:
    """A library message in the command line's words: parameter names become options.

    The library names its parameters (``approach_angles must be >= 1``,
    ``pass overwrite=True``); on the command line the same words name ``--approach-angles``
    and ``--overwrite``. A name is replaced where the message starts with it, or a
    parenthesis or ``"; "`` does, followed by ``:``, `` must`` or `` is`` (deeper in a
    message a name may mean something else, e.g. a manifest's own friction); and in
    ``name=value``. A name whose option was left at a default of None is not replaced:
    the value came from elsewhere (a file). ``aliases`` maps library names to the
    command's option destinations where they differ (``out_dir`` -> ``out``).
    """
    names: dict[str, tuple[str, bool]] = {}  # library name -> (shown as, is a flag)
    for action in parser._actions:
        if (action.dest in ("help", "_run", "_parser") or action.dest == argparse.SUPPRESS
                or action.help == argparse.SUPPRESS):  # a hidden old spelling
            continue
        if action.option_strings:
            if getattr(args, action.dest, None) is None:
                continue
            # as typed where an old spelling was (commands/_options.py), else the option's
            # own (first long) spelling: generate's grasps_per_object is --count
            shown = getattr(args, "spelled", {}).get(action.dest) or next(
                (o for o in action.option_strings if o.startswith("--")),
                action.option_strings[0])
        else:
            shown = action.metavar if isinstance(action.metavar, str) else action.dest.upper()
        names[action.dest] = (shown, action.nargs == 0)
    for name, dest in (aliases or {}).items():
        if dest in names:
            names[name] = names[dest]
    if not names:
        return message
    alternatives = "|".join(map(re.escape, sorted(names, key=len, reverse=True)))

    def option(m: re.Match) -> str:
        return names[m.group("name")][0]

    def assignment(m: re.Match) -> str:
        shown, flag = names[m.group("name")]
        value = m.group("value")
        if len(value) > 1 and value[0] == value[-1] and value[0] in "'\"":
            value = value[1:-1]  # executor='dask' -> --executor dask
        if flag:
            return shown if value == "True" else m.group(0)
        return f"{shown} {value}"

    message = re.sub(rf"(?:^|(?<=\()|(?<=; ))(?P<name>{alternatives})(?=:| must\b| is\b)",
                     option, message)
    return re.sub(rf"(?<![\w.-])(?P<name>{alternatives})=(?P<value>[^\s,;:)]+)", assignment,
                  message)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``meshgrasp`` console script; returns the exit status."""
    try:
        # builds every command's parser, which imports their option modules (numpy among
        # them): a Ctrl-C in that second of a cold start is one line too, no traceback
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("meshgrasp: interrupted", file=sys.stderr)
        return EXIT_SIGINT
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # A resumable command says how to go on after Ctrl-C or kill.
    resume = getattr(importlib.import_module(f"meshgrasp.commands.{args.command}"),
                     "RESUME_HINT", "")

    def stopped(terminated: bool) -> str:
        return (f"meshgrasp {args.command}: "
                f"{'terminated (SIGTERM)' if terminated else 'interrupted'}"
                f"{'; ' + resume if resume else ''}")

    # The reader of stdout may go away (`meshgrasp ... | head`): the command runs on, its
    # output dropped, and exits with its own status (a failed one non-zero, as ever).
    stdout = _ClosedPipeStdout.install()
    try:
        # SIGINT and SIGTERM end the command within seconds even inside a long native
        # call (a watchdog prints the same line as below and exits 128 + signum).
        with command_signals(lambda signum: stopped(signum == signal.SIGTERM)):
            status = int(args._run(args) or 0)
            stdout.flush()  # a closed pipe shows here, not in the interpreter's exit flush
            return status
    except (ValueError, OSError) as exc:
        # Bad input, or an input or output the system refuses (missing, unreadable,
        # unwritable, a full disk): the user's to fix: one clear line, no traceback.
        logging.debug("%s failed", args.command, exc_info=True)
        aliases = getattr(importlib.import_module(f"meshgrasp.commands.{args.command}"),
                          "CLI_NAMES", None)
        print(f"meshgrasp {args.command}: error: "
              f"{cli_words(str(exc), args._parser, args, aliases)}", file=sys.stderr)
        return 2
    except ImportError as exc:
        # An optional package the command needs is not installed (mujoco for --physics,
        # simulate and --settle, distributed for --executor dask, matplotlib for --sheet):
        # its message names what to pip install. Any other ImportError is a broken
        # install or a bug, and keeps its traceback.
        if "pip install" not in str(exc):
            raise
        logging.debug("%s failed", args.command, exc_info=True)
        aliases = getattr(importlib.import_module(f"meshgrasp.commands.{args.command}"),
                          "CLI_NAMES", None)
        print(f"meshgrasp {args.command}: error: "
              f"{cli_words(str(exc), args._parser, args, aliases)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        terminated = isinstance(exc, Terminated)
        print(stopped(terminated), file=sys.stderr)
        return EXIT_SIGTERM if terminated else EXIT_SIGINT
    finally:
        stdout.uninstall()


class _ClosedPipeStdout:
    """``sys.stdout`` while a command runs: a closed pipe loses the output, not the status.

    The first write or flush that fails with :class:`BrokenPipeError` (the reader went
    away) drops what is printed from then on, and, for the interpreter's own stdout,
    points its file descriptor at ``os.devnull`` so that the exit flush of what is still
    buffered does not fail again. The command is not interrupted: it writes its files and
    returns its exit status (0 when it succeeded, as ``| head`` users expect; non-zero when
    it failed, which the old "exit 0 on a broken pipe" hid). Any other error of stdout
    (``> /dev/full``) is raised, so the command reports it (status 2), and what is still
    buffered is then dropped the same way: the exit flush does not report it again.
    """

    def __init__(self, stream: TextIO | None) -> None:
        self._stream = stream
        self.lost = stream is None  # no stdout at all (its descriptor closed at start)

    @classmethod
    def install(cls) -> _ClosedPipeStdout:
        """Wrap the current ``sys.stdout`` (restored by :meth:`uninstall`)."""
        guard = cls(sys.stdout)
        sys.stdout = guard  # type: ignore[assignment]
        return guard

    def uninstall(self) -> None:
        """Flush what is left (a closed pipe dropped) and restore the wrapped stream."""
        try:
            self.flush()
        except (OSError, ValueError):  # reported (main's flush, > /dev/full), or closed:
            self._lose("unwritable")  # the rest dropped, so the exit flush cannot fail
        if sys.stdout is self:
            sys.stdout = self._stream

    def write(self, text: str) -> int:
        if not self.lost:
            try:
                return self._stream.write(text)  # type: ignore[union-attr]
            except BrokenPipeError:
                self._lose("closed (broken pipe)")
        return len(text)

    def flush(self) -> None:
        if not self.lost:
            try:
                self._stream.flush()  # type: ignore[union-attr]
            except BrokenPipeError:
                self._lose("closed (broken pipe)")

    def _lose(self, why: str) -> None:
        self.lost = True
        logging.getLogger(__name__).debug("stdout %s: output dropped", why)
        if self._stream is sys.__stdout__ and self._stream is not None:
            with contextlib.suppress(OSError, ValueError):  # no descriptor: nothing to do
                fd = self._stream.fileno()
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, fd)
                os.close(devnull)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)
