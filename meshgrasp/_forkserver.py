"""Imported first by the process pool's forkserver (private): it runs
:func:`meshgrasp._lifeline.forkserver_setup` before the server preloads the workers' modules.

Nowhere else does its import do anything (the setup needs the environment variable the
pool's start sets for the server only). No numpy here.
"""

from __future__ import annotations

from meshgrasp._lifeline import forkserver_setup

__all__: list[str] = []

forkserver_setup()
