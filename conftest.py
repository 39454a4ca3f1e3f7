"""Doctest collection: modules whose examples run MuJoCo need the physics extra.

``pip install 'meshgrasp[physics]'`` runs them; without MuJoCo they are not collected
(their tests in ``tests/`` skip the same way).
"""

import importlib.util

collect_ignore = []
if importlib.util.find_spec("mujoco") is None:
    collect_ignore.append("meshgrasp/physics/simulate.py")
