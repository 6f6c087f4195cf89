"""Architecture rules that code review alone would let slip.

1. Layering: a module imports only from its own layer or layers before it, so
   the data flow stays one-way and a newcomer finds each stage by its name.
2. Zero-shot: the parser and the planner never touch meshes or assembly.json
   (no ``zap.assembly``/``zap.verify`` imports but the verdict vocabulary, no mesh
   loading calls); they see observations, dossiers, the goal and verifier verdicts only.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "zap"
#: the data flow, bottom first; a layer may have no files yet (``execute`` is reserved for robot
#: execution, ``mating`` for the mating vocabulary)
LAYERS = ["errors", "ids", "mating", "assembly", "verify", "perception", "vlm", "parser", "planner",
          "execute", "pipeline", "bench", "cli"]
TOP_LEVEL_FREE = {"__init__", "demo"}  # package docstring and `make demo` entry sit above all
MESH_FREE = {"parser", "planner"}
FORBIDDEN_IN_MESH_FREE = ("zap.assembly", "zap.verify", "zap.perception.render",
                          "zap.perception.staging")
#: plain data the planner reads verdicts with (``Reason``); it imports no mesh code itself
VERDICT_VOCABULARY = "zap.verify.verdict"


def layer_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def imported_modules(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


SOURCES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_follow_the_data_flow(path: Path) -> None:
    own = layer_of(path)
    if own in TOP_LEVEL_FREE:
        return
    assert own in LAYERS, f"{path}: unknown layer '{own}', add it to LAYERS in its flow position"
    for name in imported_modules(path):
        if not name.startswith("zap.") and name != "zap":
            continue
        target = name.split(".")[1] if "." in name else "__init__"
        if target in ("__init__",) or target not in LAYERS:
            continue
        assert LAYERS.index(target) <= LAYERS.index(own), (
            f"{path.relative_to(PACKAGE)} ({own}) imports {name} ({target}), a later layer")


@pytest.mark.parametrize("path", [p for p in SOURCES if layer_of(p) in MESH_FREE],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_parser_and_planner_never_read_meshes(path: Path) -> None:
    for name in imported_modules(path):
        if name == VERDICT_VOCABULARY:
            continue
        assert not name.startswith(FORBIDDEN_IN_MESH_FREE), (
            f"{path.relative_to(PACKAGE)} imports {name}: the parser/planner must stay mesh-free")
    text = path.read_text(encoding="utf-8")
    for call in ("trimesh.load", "load_assembly", "assembly.json", "twin.json", "ground_truth"):
        assert call not in text, f"{path.relative_to(PACKAGE)} mentions {call}"


def test_the_verdict_vocabulary_is_plain_data() -> None:
    """The planner may import ``zap.verify.verdict`` only because it imports no zap module
    beyond the bottom layers the planner itself uses (errors, ids: no geometry)."""
    path = PACKAGE / "verify" / "verdict.py"
    assert not [n for n in imported_modules(path)
                if n.startswith("zap") and n not in ("zap.errors", "zap.ids")]
