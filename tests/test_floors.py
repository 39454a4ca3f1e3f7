"""The dependency floors of pyproject.toml are the versions .ci/floors installs and tests."""

import pathlib
import re
import tomllib

ROOT = pathlib.Path(__file__).parents[1]


#: The platform of the floor run (.ci/floors): requirements whose markers exclude it (the
#: Apple-silicon embreex) are not pinned there.
FLOOR_RUN = {"sys_platform": "linux", "platform_machine": "x86_64", "platform_release": "6.1.0",
             "python_version": "3.11", "python_full_version": "3.11.7",
             "platform_system": "Linux", "os_name": "posix", "implementation_name": "cpython",
             "platform_python_implementation": "CPython"}


def _floors(requirements):
    """``{name: version}`` of each ``name>=version`` requirement that applies to the floor
    run's platform (extras off)."""
    from packaging.requirements import Requirement

    out = {}
    for req in requirements:
        marker = Requirement(req).marker
        if marker is not None and not marker.evaluate(FLOOR_RUN):
            continue
        m = re.match(r"^([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?>=([^;,\s]+)", req)
        if m:
            out[m.group(1).lower()] = m.group(2)
    return out


def test_every_platform_with_a_wheel_gets_one_embree_binding():
    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    engines = [Requirement(r) for r in project["dependencies"]
               if r.startswith(("embreex", "pyemblite"))]

    def wanted(**platform):
        env = {**FLOOR_RUN, **platform}
        return [f"{r.name}{r.specifier}" for r in engines if r.marker.evaluate(env)]

    # one embree binding on every platform that has a wheel of either
    assert wanted() == ["embreex>=2.17.7.post5"]
    mac = dict(sys_platform="darwin", platform_system="Darwin", platform_machine="arm64")
    assert wanted(**mac, platform_release="23.4.0") == ["embreex>=4.4.0"]  # macOS 14
    assert wanted(**mac, platform_release="21.6.0") == ["pyemblite>=0.2.9"]  # macOS 12
    assert wanted(platform_machine="aarch64") == ["pyemblite>=0.2.9"]  # Linux aarch64
    assert wanted(sys_platform="darwin", platform_machine="x86_64",
                  platform_release="21.6.0") == ["embreex>=2.17.7.post5"]


def test_every_floor_is_pinned_in_the_floor_run():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    declared = _floors(project["dependencies"] + extras["dask"] + extras["parquet"]
                       + extras["physics"])
    pinned = {}
    for line in (ROOT / ".ci" / "floors.txt").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?==(\S+)$", line.split("#")[0].strip())
        if m:
            pinned[m.group(1).lower()] = m.group(2)
    assert declared and {k: pinned.get(k) for k in declared} == declared


def test_the_floor_run_installs_every_extra_that_ci_installs():
    """A floor run without an extra CI installs stops at collection (the physics tests
    once did: the floor venv had no mujoco)."""

    def extras(script):
        found = re.findall(r"-e '\.\[([a-z,]+)\]'", (ROOT / ".ci" / script).read_text())
        assert len(found) == 1, script
        return set(found[0].split(","))

    assert extras("run") <= extras("floors")
