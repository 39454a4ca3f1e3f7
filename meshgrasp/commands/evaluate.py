"""``meshgrasp evaluate``: not written yet."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``evaluate`` and its options."""
    return subparsers.add_parser("evaluate", help="(not available yet)")


def run(args: argparse.Namespace) -> int:
    """Run ``evaluate``; returns the exit status."""
    raise NotImplementedError("meshgrasp evaluate is not written yet")
