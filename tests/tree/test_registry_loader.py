"""The loader, builder, renderer and schema know node types only through the registry: a node type
registered anywhere loads, validates, builds, draws and shows in the schema with nothing else touched."""

import ast
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import py_trees
import pytest

from fcbt.tree import registry
from fcbt.tree.loader import build, load_tree
from fcbt.tree.located import TreeValidationError
from fcbt.tree.params import POSITIVE, param
from fcbt.tree.registry import NodeType, Provision, Requirement
from fcbt.tree.render import dot_graph, node_label
from fcbt.tree.schema import json_schema
from fcbt.tree.scope import Scope, Where

ROOT = Path(__file__).resolve().parents[2]
DATASET = ROOT / "datasets" / "grasp"
GENERIC_MODULES = (
    *(f"tree/{name}" for name in ("loader", "checking", "scope", "spec", "build", "provisions", "render", "schema")),
    "behaviours/reference",
)


@dataclass(frozen=True, kw_only=True)
class ProbeParams:
    """A leaf that only tests register: it beeps, and needs a tone some other probe offers."""

    times: int = param(1, doc="How many beeps.", range=POSITIVE)
    offers: str = param("", doc="A tone this probe offers.")
    needs: str = param("", doc="A tone some other probe must offer.")


class Probe(py_trees.behaviour.Behaviour):
    def __init__(self, name, params):
        super().__init__(name)
        self.params = params

    def update(self):
        return py_trees.common.Status.SUCCESS


PROBE = registry.register(
    NodeType(
        name="probe_beep",
        category="leaf",
        params=ProbeParams,
        build=lambda name, params, children, context: Probe(name, params),
        label=lambda params: f"beep x{params.times}",
        colour="#123456",
        shape="hexagon",
        detail=lambda params: f" | {params.offers or 'silent'}",
        provides=lambda params: (Provision("tone", params.offers),) if params.offers else (),
        requires=lambda params: (
            (Requirement("tone", params.needs, "nobody offers tone {key!r} (offered: {known})"),)
            if params.needs
            else ()
        ),
    )
)


def tree(tmp_path, root: str, defaults: str = "") -> Path:
    path = tmp_path / "tree.yaml"
    path.write_text(f"fcbt_tree: 1\ndemo: {{dataset: {DATASET}}}\n{defaults}root:\n{root}")
    return path


def problems(path: Path) -> list[str]:
    with pytest.raises(TreeValidationError) as caught:
        load_tree(path)
    return [str(error) for error in caught.value.errors]


def test_a_registered_leaf_loads_with_defaults_label_and_checks(tmp_path):
    path = tree(
        tmp_path,
        "  sequence:\n    - probe_beep: {offers: a}\n    - probe_beep: {needs: a, name: second}\n",
        "defaults: {probe_beep: {times: 3}}\n",
    )
    first, second = load_tree(path).root.children
    assert (first.name, first.params.times, second.name) == ("beep x3", 3, "second")
    assert node_label(first) == "beep x3 | a"
    bad = tree(tmp_path, "  sequence:\n    - probe_beep: {tone: b}\n")
    assert problems(bad) == [f"{bad}:5:20: root/sequence[0]/probe_beep: unknown parameter 'tone' for probe_beep"]
    unmet = tree(tmp_path, "  sequence:\n    - probe_beep: {offers: a}\n    - probe_beep: {needs: b}\n")
    assert problems(unmet) == [f"{unmet}:6:7: root/sequence[1]/probe_beep: nobody offers tone 'b' (offered: a)"]


def test_declared_ranges_are_checked_and_unknown_types_suggest_registered_ones(tmp_path):
    path = tree(tmp_path, "  sequence:\n    - probe_beep: {times: 0}\n    - probe_bep: {}\n")
    assert problems(path) == [
        f"{path}:5:20: root/sequence[0]/probe_beep: times must be positive, got 0",
        f"{path}:6:7: root/sequence[1]/probe_bep: unknown node type 'probe_bep' (did you mean 'probe_beep'?)",
    ]


def test_build_stamps_every_behaviour_with_its_unique_node_id(tmp_path):
    path = tree(
        tmp_path,
        "  sequence:\n    - probe_beep: {name: same}\n"
        "    - retry: {attempts: 2, child: {probe_beep: {name: same}}}\n"
        "    - timeout: {ticks: 3, child: {inverter: {child: {probe_beep: {}}}}}\n",
    )
    spec = load_tree(path)
    behaviour = build(spec.root, context=None)
    ids = [node.node_id for node in behaviour.iterate()]
    assert sorted(ids) == sorted(node.id for node in spec.root.walk())
    assert len(set(ids)) == len(ids) == 7
    assert [type(node).__name__ for node in behaviour.iterate()] == [
        "Probe",
        "Probe",
        "Retry",
        "Probe",
        "Inverter",
        "TickTimeout",
        "Sequence",
    ]


def test_drawings_and_the_schema_take_the_node_type_from_the_registry(tmp_path):
    spec = load_tree(tree(tmp_path, "  selector: [{probe_beep: {}}]\n"))
    dot = dot_graph(spec).to_string()
    assert "#123456" in dot and "hexagon" in dot and "octagon" in dot and "#d9d9f3" in dot
    assert node_label(spec.root) == "? selector (memory)"
    body = json_schema()["$defs"]["probe_beep"]["properties"]["probe_beep"]["anyOf"][1]
    assert body["properties"]["times"] == {
        "type": "integer",
        "exclusiveMinimum": 0,
        "default": 1,
        "description": "How many beeps.",
    }


def test_where_and_scope_are_values():
    where = Where(Path("a.yaml"), "a.yaml", 3, "root")
    assert where.child("/sequence", 5) == Where(Path("a.yaml"), "a.yaml", 5, "root/sequence")
    assert where.at(9).line == 9 and where.line == 3
    assert str(where.error("bad")) == "a.yaml:3:1: root: bad"
    assert Scope().defaults_for("servo") == {}


def _string_constants(module: str) -> set[str]:
    source = (ROOT / "fcbt" / f"{module}.py").read_text()
    return {node.value for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Constant)}


@pytest.mark.parametrize("module", GENERIC_MODULES)
def test_the_generic_modules_name_no_node_type(module):
    assert _string_constants(module) & set(registry.names()) == set()


def test_the_tree_language_and_the_leaves_import_neither_torch_nor_robosuite():
    code = (
        "import sys, fcbt.behaviours, fcbt.tree.loader, fcbt.tree.schema, fcbt.tree.render, fcbt.behaviours.reference\n"
        "from fcbt.tree import registry\nregistry.names()\n"
        "print(sorted({'torch', 'robosuite', 'lerobot'} & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


def test_load_tree_alone_knows_the_built_in_leaves_through_fcbt_s_own_entry_point(tmp_path):
    """A library user who imports only the loader gets every built-in node type (fcbt's leaves are its own
    plugin in the ``fcbt.nodes`` group), and the tree language still imports no leaf."""
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    script = (
        "import sys\n"
        "from fcbt.tree.loader import load_tree\n"
        "assert 'fcbt.behaviours' not in sys.modules\n"
        f"tree = load_tree({str(repo / 'tasks' / 'grasp.yaml')!r})\n"
        "assert 'fcbt.behaviours' in sys.modules\n"
        "print(tree.name)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip()
