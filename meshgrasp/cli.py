"""The ``meshgrasp`` command line: a thin layer over the library.

Each subcommand lives in its own module under :mod:`meshgrasp.commands` with two
functions, ``add_parser(subparsers)`` and ``run(args) -> int``. Command modules import
the heavy parts of the library inside ``run`` so that ``meshgrasp --help`` is instant.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import signal
import sys
from collections.abc import Sequence

from meshgrasp import __version__
from meshgrasp.termination import EXIT_SIGINT, EXIT_SIGTERM, Terminated, command_signals

__all__ = ["COMMANDS", "DESCRIPTION", "build_parser", "cli_words", "main"]

COMMANDS = ("evaluate", "sample", "view", "generate", "export", "simulate")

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
    parser = build_parser()
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # A resumable command says how to go on after Ctrl-C or kill.
    resume = getattr(importlib.import_module(f"meshgrasp.commands.{args.command}"),
                     "RESUME_HINT", "")

    def stopped(terminated: bool) -> str:
        return (f"meshgrasp {args.command}: "
                f"{'terminated (SIGTERM)' if terminated else 'interrupted'}"
                f"{'; ' + resume if resume else ''}")

    try:
        # SIGINT and SIGTERM end the command within seconds even inside a long native
        # call (a watchdog prints the same line as below and exits 128 + signum).
        with command_signals(lambda signum: stopped(signum == signal.SIGTERM)):
            return int(args._run(args) or 0)
    except BrokenPipeError:
        # The reader went away (`meshgrasp ... | head`): not an error of the command, whose
        # files are written; stdout goes to devnull so the exit flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as exc:
        # Bad input, or an input or output the system refuses (missing, unreadable,
        # unwritable, a full disk): the user's to fix: one clear line, no traceback.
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
