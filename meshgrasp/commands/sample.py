"""``meshgrasp sample``: not written yet."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``sample`` and its options."""
    return subparsers.add_parser("sample", help="(not available yet)")


def run(args: argparse.Namespace) -> int:
    """Run ``sample``; returns the exit status."""
    raise NotImplementedError("meshgrasp sample is not written yet")
