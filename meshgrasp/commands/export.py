"""``meshgrasp export``: not written yet."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``export`` and its options."""
    return subparsers.add_parser("export", help="(not available yet)")


def run(args: argparse.Namespace) -> int:
    """Run ``export``; returns the exit status."""
    raise NotImplementedError("meshgrasp export is not written yet")
