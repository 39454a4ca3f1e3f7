"""The package itself: cheap import, every public name resolves, containers behave."""

import ast
import functools
import importlib
import inspect
import json
import pathlib
import pkgutil
import re
import subprocess
import sys

import numpy as np
import pytest

import meshgrasp
import meshgrasp.statics
from meshgrasp.grasps import ContactSets, Grasps


@pytest.fixture(scope="module")
def fresh_imports() -> dict[str, set[str]]:
    """The top-level packages a fresh interpreter holds after ``import meshgrasp``
    (``"meshgrasp"``) and then after ``from meshgrasp import viz`` (``"viz"``): one
    interpreter for both checks."""
    code = ("import json, sys\n"
            "def loaded():\n    return sorted({m.split('.')[0] for m in sys.modules})\n"
            "import meshgrasp\nafter_import = loaded()\nfrom meshgrasp import viz\n"
            "print(json.dumps({'meshgrasp': after_import, 'viz': loaded()}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return {k: set(v) for k, v in json.loads(out.stdout).items()}


def test_import_loads_no_heavy_dependency(fresh_imports):
    heavy = {"trimesh", "fcl", "rerun", "coacd", "clarabel", "highspy", "h5py", "scipy"}
    assert "meshgrasp" in fresh_imports["meshgrasp"]
    assert heavy & fresh_imports["meshgrasp"] == set()


@pytest.mark.parametrize("name", [n for n in meshgrasp.__all__ if n != "__version__"])
def test_every_public_name_resolves(name):
    assert getattr(meshgrasp, name) is not None


@pytest.mark.parametrize("package", ["meshgrasp", "meshgrasp.viz"])
def test_public_api_is_listed_once_in_the_stub(package):
    """The ``__init__.pyi`` stub is the list: ``_EXPORTS`` is read from it, ``__all__``
    derives from it, and ``__init__.py`` holds no second copy (no TYPE_CHECKING block)."""
    from meshgrasp._lazy import stub_exports

    module = importlib.import_module(package)
    stub = pathlib.Path(module.__file__).with_suffix(".pyi")
    tree = ast.parse(stub.read_text())
    listed = {alias.name: node.module for node in tree.body
              if isinstance(node, ast.ImportFrom) and node.module != "typing"
              for alias in node.names}
    assert module._EXPORTS == listed == stub_exports(module.__file__)
    extra = ["__version__"] if package == "meshgrasp" else []
    assert module.__all__ == sorted([*extra, *listed])
    source = ast.parse(inspect.getsource(module))
    assert not [n for n in ast.walk(source) if isinstance(n, ast.If)
                and "TYPE_CHECKING" in ast.unparse(n.test)]
    for name, where in listed.items():
        assert getattr(module, name) is getattr(importlib.import_module(where), name)


def test_every_stub_ships_with_its_package():
    import tomllib

    root = pathlib.Path(meshgrasp.__file__).parent
    data = tomllib.loads((root.parent / "pyproject.toml").read_text())
    shipped = data["tool"]["setuptools"]["package-data"]
    stubs = sorted(root.rglob("__init__.pyi"))
    assert len(stubs) >= 2
    for stub in stubs:
        package = ".".join(stub.parent.relative_to(root.parent).parts)
        assert "__init__.pyi" in shipped.get(package, []), package


def test_stub_exports_refuses_a_stub_import_that_is_not_a_reexport(tmp_path):
    from meshgrasp._lazy import stub_exports

    (tmp_path / "__init__.pyi").write_text("from meshgrasp.grasps import Grasps as G\n")
    with pytest.raises(ValueError, match="not an explicit re-export"):
        stub_exports(tmp_path / "__init__.py")


def test_viz_is_lazy_and_lists_every_public_name(fresh_imports):
    heavy = {"rerun", "matplotlib", "trimesh", "scipy", "h5py"}
    assert heavy & fresh_imports["viz"] == set()
    import meshgrasp.viz as viz

    assert {"log_dataset", "contact_sheet", "read_object", "log_grasp_scene",
            "open_recording", "VIRIDIS"} <= set(viz.__all__)
    assert viz.sheet.contact_sheet is viz.contact_sheet  # submodules still reachable


def test_statics_api_is_declared_once():
    """``__all__`` derives from ``_EXPORTS`` and the TYPE_CHECKING imports name the same."""
    package = meshgrasp.statics
    assert package.__all__ == sorted(package._EXPORTS)
    tree = ast.parse(inspect.getsource(package))
    block = next(node for node in tree.body
                 if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING")
    imports = [(alias, node.module) for node in block.body
               if isinstance(node, ast.ImportFrom) for alias in node.names]
    assert all(alias.asname == alias.name for alias, _ in imports)  # explicit re-exports
    assert {alias.name: module for alias, module in imports} == package._EXPORTS


def test_statics_api_is_the_union_of_its_modules_all():
    """Every name a statics module makes public is exported, by that module (METHODS, of
    closure and of resistance, is closure's)."""
    modules = sorted(set(meshgrasp.statics._EXPORTS.values()))
    for m in modules:
        for name in importlib.import_module(m).__all__:
            assert name in meshgrasp.statics._EXPORTS, (m, name)
    for name, m in meshgrasp.statics._EXPORTS.items():
        assert name in importlib.import_module(m).__all__, (m, name)
    assert meshgrasp.statics._EXPORTS["METHODS"] == "meshgrasp.statics.closure"


@pytest.mark.parametrize("name", meshgrasp.statics.__all__)
def test_every_statics_name_resolves(name):
    assert getattr(meshgrasp.statics, name) is getattr(
        importlib.import_module(meshgrasp.statics._EXPORTS[name]), name)


def test_unknown_name_raises_attribute_error():
    with pytest.raises(AttributeError, match="no_such_thing"):
        meshgrasp.no_such_thing  # noqa: B018


def test_no_package_exports_a_name_that_one_of_its_submodules_has():
    """Importing a submodule binds it on its package: ``meshgrasp.mesh.decompose`` was the
    function until something imported the module of that name, then the module."""
    packages = ["meshgrasp", *(m.name for m in pkgutil.walk_packages(
        meshgrasp.__path__, "meshgrasp.") if m.ispkg)]
    clashes = []
    for name in packages:
        package = importlib.import_module(name)
        modules = {m.name for m in pkgutil.iter_modules(package.__path__)}
        clashes += [f"{name}.{n}" for n in sorted(modules & set(getattr(package, "__all__", ())))]
    assert not clashes
    for module in ("meshgrasp.mesh.convex_parts", "meshgrasp.scene.settling"):
        importlib.import_module(module)
    assert callable(meshgrasp.mesh.decompose) and callable(meshgrasp.scene.settle)


def _grasps(n):
    rng = np.random.default_rng(0)
    return Grasps(poses=np.tile(np.eye(4), (n, 1, 1)), widths=rng.random(n),
                  contacts=rng.random((n, 2, 3)), normals=rng.random((n, 2, 3)),
                  force_closure=rng.random(n) > 0.5, epsilon=rng.random(n),
                  tcp_offsets=np.full(n, 0.1034))


def test_grasps_index_slice_and_mask_keep_rows_aligned():
    g = _grasps(6)
    assert len(g[2]) == 1 and g[2].widths[0] == g.widths[2]
    assert len(g[-1]) == 1 and g[-1].epsilon[0] == g.epsilon[-1]
    assert np.array_equal(g[1:4].contacts, g.contacts[1:4])
    sub = g[g.force_closure]
    assert np.all(sub.force_closure) and len(sub) == int(g.force_closure.sum())


def test_integer_index_out_of_range_raises_index_error():
    g = _grasps(3)
    assert g[-3].widths[0] == g.widths[0]
    with pytest.raises(IndexError, match="out of range"):
        g[3]
    with pytest.raises(IndexError, match="out of range"):
        g[-4]


def test_sorted_best_first_orders_epsilon_descending():
    g = _grasps(10)
    s = g.sorted_best_first()
    assert np.all(np.diff(s.epsilon) <= 0)
    # every column moves with its epsilon: the rows are reordered, not just one column
    row_of = {e: i for i, e in enumerate(g.epsilon.tolist())}
    order = [row_of[e] for e in s.epsilon.tolist()]
    assert sorted(order) == list(range(10))
    assert s == g[np.array(order)]


def test_concatenate_round_trips_a_split():
    g = _grasps(7)
    assert Grasps.concatenate([g[:3], g[3:]]) == g


def test_columns_of_unequal_length_are_rejected():
    with pytest.raises(ValueError, match="same length"):
        ContactSets(contacts=np.zeros((2, 3, 3)), normals=np.zeros((2, 3, 3)),
                    force_closure=np.zeros(3, bool), epsilon=np.zeros(2))


def test_a_container_prints_as_one_line_of_counts_and_shapes():
    g = _grasps(200)  # the dataclass repr printed every array: pages for 200 grasps
    closure = int(g.force_closure.sum())
    assert repr(g) == (f"Grasps(200 grasps, {closure} force closure; poses (200, 4, 4), "
                       "widths (200,), contacts (200, 2, 3), normals (200, 2, 3), "
                       "force_closure (200,), epsilon (200,), tcp_offsets (200,))")
    assert repr(ContactSets.empty(3)) == ("ContactSets(0 sets, 0 force closure; contacts "
                                          "(0, 3, 3), normals (0, 3, 3), force_closure (0,), "
                                          "epsilon (0,))")


def test_empty_containers_have_zero_rows_and_right_shapes():
    assert len(Grasps.empty()) == 0 and Grasps.empty().poses.shape == (0, 4, 4)
    assert ContactSets.empty(4).contacts.shape == (0, 4, 3)


#: What the statics never need: the mesh, collision, viewer, file and decomposition packages.
_NOT_FOR_STATICS = {"trimesh", "fcl", "rerun", "h5py", "coacd", "mujoco", "embreex",
                    "pyemblite", "manifold3d"}


def test_statics_import_no_mesh_collision_viewer_file_or_decomposition_package():
    """The quick run's check, from the import statements (late ones too): the modules that
    importing meshgrasp.statics can reach import none of those (a fresh interpreter that
    computes with them is the slow test below)."""
    graph = _import_graph()
    outside = {name: {alias.name if isinstance(node, ast.Import) else node.module
                      for node in nodes if isinstance(node, ast.Import)
                      or (node.module and node.level == 0) for alias in node.names}
               for _, name, nodes in _parsed_imports()}
    todo = [m for m in graph if m == "meshgrasp.statics" or m.startswith("meshgrasp.statics.")]
    reached: set[str] = set()
    while todo:
        module = todo.pop()
        if module not in reached:
            reached.add(module)
            parents = [".".join(module.split(".")[:i]) for i in range(1, module.count(".") + 1)]
            todo += [*graph[module], *parents]
    packages = {n.split(".")[0] for m in reached for n in outside[m]}
    assert {"meshgrasp.statics.closure", "meshgrasp"} <= reached and "scipy" in packages
    assert packages & _NOT_FOR_STATICS == set()


@pytest.mark.slow
def test_statics_load_no_mesh_collision_viewer_file_or_decomposition_package():
    """Computing W, closure, epsilon and exact closure needs numpy, scipy and the solvers."""
    code = """
import sys
import numpy as np
import meshgrasp.statics as st
p = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])
n = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
W = st.wrench_matrix(p, n, friction=0.5, torsion=0.002, num_edges=8)
assert st.is_force_closure(W) and st.epsilon_quality(W) > 0
assert st.is_force_closure_exact(p, n, friction=0.5, torsion=0.002)
st.closure_and_epsilon(W[None])
heavy = {"trimesh", "fcl", "rerun", "h5py", "coacd", "mujoco", "embreex", "pyemblite", "manifold3d"}
print(sorted(heavy & {m.split(".")[0] for m in sys.modules}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def _library_modules():
    import pkgutil

    for info in pkgutil.walk_packages(meshgrasp.__path__, "meshgrasp."):
        last = info.name.rsplit(".", 1)[-1]
        if not last.startswith("_") and ".commands" not in info.name:
            yield info.name


@pytest.mark.parametrize("name", sorted(_library_modules()))
def test_every_public_module_declares_its_names(name):
    module = importlib.import_module(name)
    assert isinstance(module.__all__, list | tuple)
    assert [n for n in module.__all__ if not hasattr(module, n)] == []


@pytest.mark.parametrize("name", sorted(meshgrasp._EXPORTS))
def test_every_top_level_name_is_public_in_its_module(name):
    assert name in importlib.import_module(meshgrasp._EXPORTS[name]).__all__


def _every_import(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement of a module, in function bodies too, but not those under
    ``if TYPE_CHECKING:`` (its ``else:`` branch counts). Only statements are walked (an
    import is one, and no expression holds a statement): a tenth of the nodes."""
    found: list[ast.Import | ast.ImportFrom] = []

    def walk(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if not isinstance(child, ast.stmt | ast.excepthandler | ast.match_case):
                continue
            if isinstance(child, ast.If) and ast.unparse(child.test) in (
                    "TYPE_CHECKING", "typing.TYPE_CHECKING"):
                for other in child.orelse:
                    visit(other)
                continue
            visit(child)

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        walk(node)

    walk(tree)
    return found


#: A line that starts an import statement, or an ``if TYPE_CHECKING:`` block.
_IMPORT_LINE = re.compile(r"^([ \t]*)(?:(?:import|from)[ \t]|(if[ \t]+(?:typing\.)?"
                          r"TYPE_CHECKING[ \t]*:[ \t]*(?:#.*)?$))", re.M)


def _quick_imports(source: str) -> list[ast.Import | ast.ImportFrom]:
    """What :func:`_every_import` finds in ``source``, read from the lines that start an
    import (a tenth of :func:`ast.parse`'s time on the package): each such logical line
    is parsed alone, and an ``if TYPE_CHECKING:`` block (up to the next line indented as
    far as its ``if``, where an ``else:`` counts again) is left out. Lines inside strings
    and statements after a ``;`` or a ``:`` on one line could tell it apart from the
    parser: the slow test below holds the two equal on the whole package."""
    lines = source.split("\n")
    found: list[ast.Import | ast.ImportFrom] = []
    skip_to = 0  # lines before this index are in an ``if TYPE_CHECKING:`` body
    for match in _IMPORT_LINE.finditer(source):
        first = source.count("\n", 0, match.start())
        if first < skip_to:
            continue
        indent = len(match.group(1))
        if match.group(2):  # the block runs to the next line indented no further
            end = first + 1
            while end < len(lines) and (not lines[end].strip()
                                        or lines[end].lstrip().startswith("#")
                                        or len(lines[end]) - len(lines[end].lstrip()) > indent):
                end += 1
            skip_to = end
            continue
        last, text = first, lines[first].strip()
        while (text.count("(") > text.count(")") or text.endswith("\\")) and last + 1 < len(
                lines):
            last += 1
            text += "\n" + lines[last]
        try:
            body = ast.parse(text).body
        except SyntaxError:  # prose in a string that starts with "from" or "import"
            continue
        for node in body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                node.lineno += first
                found.append(node)
    return found


def _modules() -> list[tuple[pathlib.Path, str]]:
    """(path, dotted module name) of every module of meshgrasp, sorted by path."""
    root = _package_root()
    found = []
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        found.append((path, ".".join(parts[:-1] if parts[-1] == "__init__" else parts)))
    return found


@functools.cache
def _parsed_imports() -> tuple[tuple[pathlib.Path, str, list], ...]:
    """(path, dotted module name, :func:`_quick_imports` of it) for every module of
    meshgrasp, sorted by path: the package read once for all the house tests."""
    return tuple((path, module, _quick_imports(path.read_text()))
                 for path, module in _modules())


@functools.cache
def _import_graph() -> dict[str, set[str]]:
    """meshgrasp's modules and the meshgrasp modules each imports (any import statement)."""
    graph: dict[str, set[str]] = {}
    for _, name, nodes in _parsed_imports():
        deps = set()
        for node in nodes:
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
        graph[name] = deps
    return {m: {d for d in deps if d in graph and d != m and not d.startswith(m + ".")}
            for m, deps in graph.items()}


_SOME_IMPORTS = ("import a\n"
                 "if TYPE_CHECKING:\n    import b\n\n    # a comment\n    from b import (\n"
                 "        y,\n    )\nelse:\n    import c\n"
                 "def f():\n    from d import x\n"
                 "    if typing.TYPE_CHECKING:  # why\n        import b\n"
                 "    class K:\n        import e\n")


@pytest.mark.parametrize("read", [lambda text: _every_import(ast.parse(text)), _quick_imports],
                         ids=["parsed", "quick"])
def test_every_import_is_found_in_function_bodies_but_not_under_type_checking(read):
    names = [(n.module if isinstance(n, ast.ImportFrom) else n.names[0].name, n.lineno)
             for n in read(_SOME_IMPORTS)]
    assert names == [("a", 1), ("c", 10), ("d", 12), ("e", 16)]


@pytest.mark.slow
def test_the_quick_import_reader_finds_what_the_parser_finds_in_every_module():
    """The house tests read the imports with :func:`_quick_imports`: on every module of
    the package it finds the statements :func:`ast.parse` and :func:`_every_import` do."""
    for path, _ in _modules():
        text = path.read_text()
        assert [(n.lineno, ast.dump(n)) for n in _quick_imports(text)] == [
            (n.lineno, ast.dump(n)) for n in _every_import(ast.parse(text))], path


def test_the_late_import_of_the_dataset_worker_is_in_the_graph():
    """The graph counts late imports: the worker imports physics_labels in a function."""
    assert "meshgrasp.dataset.physics_labels" in _import_graph()["meshgrasp.dataset._worker"]


def test_the_package_imports_itself_without_a_cycle():
    """Imports between meshgrasp's modules form no cycle, late imports (in function bodies)
    counted too; only those under ``if TYPE_CHECKING:`` are left out."""
    graph = _import_graph()
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph[m]):
            assert state.get(d) != 1, " -> ".join([*path[path.index(d):], d])
            if d not in state:
                visit(d, [*path, d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


#: Command modules that still import numpy for more than formatting (issue 20: to move
#: into the library); the test fails when one more starts, and when one of these stops.
_COMMANDS_WITH_NUMPY = {"meshgrasp.commands.sample"}


def _command_modules() -> dict[str, list[ast.Import | ast.ImportFrom]]:
    """The import statements of each module of commands/ (not its ``__init__``)."""
    return {module: nodes for path, module, nodes in _parsed_imports()
            if path.parent == _package_root() / "commands" and path.stem != "__init__"}


def _imported(nodes: list[ast.Import | ast.ImportFrom]) -> list[tuple[str, str | None]]:
    """``(module, name)`` of every import of a module (``name`` None for ``import m``)."""
    out: list[tuple[str, str | None]] = []
    for node in nodes:
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names]
        elif node.module:
            out += [(node.module, a.name) for a in node.names]
    return out


def test_commands_hold_no_library_logic():
    """commands/ parse, call the library and print: they read no HDF5 themselves
    (no h5py), take no private name from a library module, and, but for the modules
    still listed, import no numpy."""
    with_numpy = set()
    for name, nodes in _command_modules().items():
        for module, imported in _imported(nodes):
            top = module.split(".")[0]
            assert top != "h5py", f"{name} imports h5py"
            if top == "numpy":
                with_numpy.add(name)
            if module.startswith("meshgrasp.") and not module.startswith(
                    "meshgrasp.commands") and imported is not None:
                assert not imported.startswith("_"), f"{name} imports {module}.{imported}"
    assert with_numpy == _COMMANDS_WITH_NUMPY


#: meshgrasp.__all__ before the stub (issue 20): every one of these names must keep working
_KEPT = ["ContactSets", "GenerateOptions", "GraspObject", "Grasps", "ParallelJawGripper",
         "__version__", "close_jaws", "epsilon_quality", "evaluate_poses", "generate",
         "is_force_closure", "is_force_closure_exact", "load_object", "read_poses",
         "sample_antipodal_grasps", "sample_contact_sets", "sample_contacts",
         "volume_quality", "wrench_matrix"]


def test_the_names_users_have_are_still_public():
    """The quick run's check (a fresh interpreter's, below, is slow)."""
    assert set(_KEPT) <= set(meshgrasp.__all__)
    assert all(getattr(meshgrasp, n) is not None for n in _KEPT)


@pytest.mark.slow
def test_the_names_users_have_keep_working_after_a_plain_import():
    code = ("import meshgrasp; "
            f"assert all(getattr(meshgrasp, n) is not None for n in {_KEPT!r}); "
            "assert all(getattr(meshgrasp.statics, n) is not None "
            "for n in meshgrasp.statics.__all__); "
            "assert callable(meshgrasp.physics.simulate.simulate_grasps); "
            "assert callable(meshgrasp.dataset.load) and callable(meshgrasp.viz.log_dataset)")
    subprocess.run([sys.executable, "-c", code], check=True)
    assert set(_KEPT) <= set(meshgrasp.__all__)


# ---------------------------------------------------------------------------- the house
#: The folders, lowest first: a module imports only from its own folder's layer or a lower
#: one. "" is the package root (the shared base: checks, files, frames, grasps, limits,
#: tolerances, ...); cli.py and __main__.py sit with commands/ at the top.
LAYERS = ("", "statics", "mesh", "gripper", "evaluate", "sampling", "formats", "physics",
          "dataset", "scene", "viz", "commands")

#: The root's private modules are the package's shared base, open to every folder.
SHARED_PRIVATE = ("_checks", "_files", "_lazy", "_lifeline", "_strict_json")


def _package_root() -> pathlib.Path:
    return pathlib.Path(meshgrasp.__file__).parent


def _folder_of(module: str) -> str:
    """The folder (a LAYERS entry) of a dotted meshgrasp module name."""
    parts = module.split(".")
    if len(parts) > 1 and (_package_root() / parts[1]).is_dir():
        return parts[1]
    return "commands" if parts[1:2] in (["cli"], ["__main__"]) else ""


@functools.cache
def _module_of(dotted: str) -> str | None:
    """The longest prefix of ``dotted`` that is a meshgrasp module (the rest is a name)."""
    parts = dotted.split(".")
    base = _package_root().parent
    while parts:
        path = base.joinpath(*parts)
        if path.with_suffix(".py").exists() or (path / "__init__.py").exists():
            return ".".join(parts)
        parts = parts[:-1]
    return None


@functools.cache
def _imports_by_module() -> tuple[tuple[str, str, str], ...]:
    """(importing module, path:line, imported dotted name) for every meshgrasp import of
    every module, late imports included, ``if TYPE_CHECKING:`` left out."""
    return tuple(_walk_imports())


def _walk_imports():
    root = _package_root()
    for path, module, nodes in _parsed_imports():
        for node in nodes:
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                if name.split(".")[0] == "meshgrasp":
                    yield module, f"{path.relative_to(root.parent)}:{node.lineno}", name


def _private_crossings(rows) -> list[str]:
    """The rows (module, where, imported name) that take a ``_private`` module or name of
    another folder (the root's shared private base excepted)."""
    found = []
    for module, where, name in rows:
        if _folder_of(_module_of(name) or name) == _folder_of(module):
            continue
        private = [p for p in name.split(".")[1:] if p.startswith("_") and not p.startswith("__")]
        if private and not (_folder_of(name) == "" and private == [name.split(".")[1]]
                            and private[0] in SHARED_PRIVATE):
            found.append(f"{where}: {name}")
    return found


def _upward_imports(rows) -> list[str]:
    """The rows (module, where, imported name) that import from a higher layer."""
    found = []
    for module, where, name in rows:
        target = _module_of(name)
        if target is None:
            continue
        if LAYERS.index(_folder_of(target)) > LAYERS.index(_folder_of(module)):
            found.append(f"{where}: {module} -> {target}")
    return found


def test_no_module_imports_a_private_name_of_another_folder():
    """A folder's ``_private`` modules and names are its own; other folders reach its
    public names only (the root's shared private base excepted)."""
    assert _private_crossings(_imports_by_module()) == []


def test_imports_run_down_the_layers():
    """No module imports from a folder above its own (late imports counted)."""
    assert _upward_imports(_imports_by_module()) == []


def test_every_folder_of_the_package_has_its_layer():
    folders = {p.name for p in _package_root().iterdir()
               if (p / "__init__.py").exists() and p.name != "data"}
    assert folders <= set(LAYERS)


def test_the_house_checks_see_a_private_import_and_an_upward_one():
    """The checks above find what they look for (a rule that cannot fail is no rule)."""
    rows = [
        # a private name of another folder, and one of another folder's private modules
        ("meshgrasp.sampling.antipodal", "a:1", "meshgrasp.mesh.surface._cached_scene"),
        ("meshgrasp.evaluate.robust", "b:1", "meshgrasp.statics._certify.decide"),
        # the gripper layer sits above the mesh layer; commands sit above everything
        ("meshgrasp.mesh.sizes", "c:1", "meshgrasp.gripper.parallel_jaw.ParallelJawGripper"),
        ("meshgrasp.frames", "d:1", "meshgrasp.cli.main"),
        # allowed: inside one folder, the root's shared private base, downward
        ("meshgrasp.statics.closure", "e:1", "meshgrasp.statics._lp._solve"),
        ("meshgrasp.mesh.objects", "f:1", "meshgrasp._checks.check_positive"),
        ("meshgrasp.gripper.jaws", "g:1", "meshgrasp.mesh.surface.first_hits"),
    ]
    assert _private_crossings(rows) == ["a:1: meshgrasp.mesh.surface._cached_scene",
                                        "b:1: meshgrasp.statics._certify.decide"]
    assert _upward_imports(rows) == [
        "c:1: meshgrasp.mesh.sizes -> meshgrasp.gripper.parallel_jaw",
        "d:1: meshgrasp.frames -> meshgrasp.cli"]
