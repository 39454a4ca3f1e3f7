"""The ``meshgrasp`` command line: a thin layer over the library.

Each subcommand lives in its own module under :mod:`meshgrasp.commands` with two
functions, ``add_parser(subparsers)`` and ``run(args) -> int``. Command modules import
the heavy parts of the library inside ``run`` so that ``meshgrasp --help`` is instant.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from meshgrasp import __version__
from meshgrasp.termination import EXIT_SIGINT, EXIT_SIGTERM, Terminated, sigterm_raises

COMMANDS = ("evaluate", "sample", "view", "generate", "export", "simulate")

DESCRIPTION = """\
Analytic grasp sampling and evaluation on triangle meshes.

Typical use:
  meshgrasp evaluate                         score the bundled example grasp
  meshgrasp sample assets/mug.obj            sample and score parallel-jaw grasps
  meshgrasp view assets/mug.obj --save mug.rrd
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
        command_parser.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``meshgrasp`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # A resumable command says how to go on after Ctrl-C or kill.
    resume = getattr(importlib.import_module(f"meshgrasp.commands.{args.command}"),
                     "RESUME_HINT", "")
    try:
        with sigterm_raises():
            return int(args._run(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        # Bad input is the user's to fix: one clear line, no traceback.
        print(f"meshgrasp {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        terminated = isinstance(exc, Terminated)
        print(f"meshgrasp {args.command}: {'terminated (SIGTERM)' if terminated else 'interrupted'}"
              f"{'; ' + resume if resume else ''}", file=sys.stderr)
        return EXIT_SIGTERM if terminated else EXIT_SIGINT
