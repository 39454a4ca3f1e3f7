"""The dependency floors of pyproject.toml are the versions .ci/floors installs and tests."""

import pathlib
import re
import tomllib

ROOT = pathlib.Path(__file__).parents[1]


def _floors(requirements):
    """``{name: version}`` of each ``name>=version`` requirement (extras and markers off)."""
    out = {}
    for req in requirements:
        m = re.match(r"^([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?>=([^;,\s]+)", req)
        if m:
            out[m.group(1).lower()] = m.group(2)
    return out


def test_every_floor_is_pinned_in_the_floor_run():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    declared = _floors(project["dependencies"] + extras["dask"] + extras["parquet"])
    pinned = {}
    for line in (ROOT / ".ci" / "floors.txt").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?==(\S+)$", line.split("#")[0].strip())
        if m:
            pinned[m.group(1).lower()] = m.group(2)
    assert declared and {k: pinned.get(k) for k in declared} == declared
