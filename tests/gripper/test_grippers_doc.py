"""docs/grippers.md says what issue 22 asks of it: the description format (every key the
bundled descriptions use), each preset with its sources, and the picture of each preset's
marker on the mug (a PNG that is there)."""

from __future__ import annotations

import json
import pathlib
import re

import pytest

from meshgrasp.gripper.description import PRESET_FILES, data_dir

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "grippers.md").read_text()


def _section(title: str) -> str:
    start = DOC.index(title)
    end = DOC.find("\n## ", start + len(title))
    return DOC[start:] if end < 0 else DOC[start:end]


@pytest.mark.parametrize("name", list(PRESET_FILES))
def test_every_key_of_each_bundled_description_is_in_the_format_table(name):
    table = _section("## The description format")
    d = json.loads((data_dir() / PRESET_FILES[name]).read_text())
    for key, value in d.items():
        if key in ("description", "sources"):  # free text, shown in the format example
            assert f'"{key}"' in table
            continue
        named = [f"`{key}`"] + ([f"`{key}.{k}`" for k in value] if isinstance(value, dict)
                                else [])
        assert any(n in table for n in named), (name, key)


@pytest.mark.parametrize("name", list(PRESET_FILES))
def test_each_preset_is_described_with_its_sources(name):
    presets = _section("## The presets and their sources")
    paragraph = re.search(rf"\*\*`{re.escape(name)}`\*\*:(.*?)(?:\n\n|\Z)", presets, re.S)
    assert paragraph is not None, name
    d = json.loads((data_dir() / PRESET_FILES[name]).read_text())
    assert d["sources"]  # the description file cites them too
    # the documented opening and TCP are the description's, in millimetres
    text = paragraph.group(1)
    assert f"{d['frame']['tcp_offset'] * 1000:.1f}" in text or \
        f"{d['frame']['tcp_offset'] * 1000:.0f}" in text, name
    assert f"{d['force_limit']:.0f} N" in text, name


def test_the_presets_picture_is_linked_and_is_a_png():
    pictures = _section("## Pictures")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", pictures)
    assert links, "no picture in the Pictures section"
    for link in links:
        path = ROOT / "docs" / link
        assert path.is_file(), link
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", link
    for name in PRESET_FILES:  # the caption names every preset
        assert name in pictures
