"""Object manifests as other tools write them (meshgrasp.dataset.objectsets)."""

from __future__ import annotations

import pytest

from meshgrasp.dataset import objectsets

BOM = "\ufeff"  # what Excel's "CSV UTF-8" and Windows Notepad put first


@pytest.mark.parametrize("name, text", [
    ("m.csv", "file,scale\n{mesh},0.5\n"),
    ("m.json", '[{{"file": "{mesh}", "scale": 0.5}}]'),
    ("m.txt", "{mesh}\n"),
])
def test_a_manifest_that_starts_with_a_byte_order_mark_reads_as_without_one(
        tmp_path, caplog, name, text):
    (tmp_path / "box.obj").write_text("v 0 0 0\n")
    manifest = tmp_path / name
    manifest.write_text(BOM + text.format(mesh=tmp_path / "box.obj"), encoding="utf-8")
    (found,) = objectsets.resolve_objects(manifest)
    assert found.key == "box" and found.file == str(tmp_path / "box.obj")
    assert found.scale == (1.0 if name == "m.txt" else 0.5)
    assert "no such file" not in caplog.text
