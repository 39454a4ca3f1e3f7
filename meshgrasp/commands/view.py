"""``meshgrasp view``: not written yet."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``view`` and its options."""
    return subparsers.add_parser("view", help="(not available yet)")


def run(args: argparse.Namespace) -> int:
    """Run ``view``; returns the exit status."""
    raise NotImplementedError("meshgrasp view is not written yet")
