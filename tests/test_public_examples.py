"""Each function and class of the top-level face (``meshgrasp.<name>``) has a doctested
Examples section, as the README says of exported functions (audit A8: ``generate`` and
``GraspObject`` had none)."""

import inspect

import pytest

import meshgrasp


@pytest.mark.parametrize("name", [n for n in meshgrasp.__all__ if n != "__version__"])
def test_every_top_level_name_has_an_examples_section(name):
    value = getattr(meshgrasp, name)
    assert inspect.isfunction(value) or inspect.isclass(value)
    assert "\n    Examples\n    --------\n" in (value.__doc__ or ""), name


def test_the_package_docstring_names_only_top_level_names():
    """help(meshgrasp) starts with where to start (audit A8: it spoke only of the lazy
    loader); every name it points at is one of the face's."""
    import re

    named = set(re.findall(r":(?:func|class):`(\w+)`", meshgrasp.__doc__))
    assert {"load_object", "sample_antipodal_grasps", "Grasps"} <= named
    assert named <= set(meshgrasp.__all__)
