"""``meshgrasp generate``: not written yet."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``generate`` and its options."""
    return subparsers.add_parser("generate", help="(not available yet)")


def run(args: argparse.Namespace) -> int:
    """Run ``generate``; returns the exit status."""
    raise NotImplementedError("meshgrasp generate is not written yet")
