"""The shipped parameter files and README parameter tables equal what their schemas generate
(``ros2_ws/gen_docs.py``): a schema edit without regenerating them fails here."""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

import pytest
from helpers.workspace import WORKSPACE


def _gen_docs() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_docs", WORKSPACE.ws / "gen_docs.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["gen_docs"] = module
    spec.loader.exec_module(module)
    return module


GEN = _gen_docs()


@pytest.mark.parametrize("doc", GEN.DOCS, ids=lambda d: f"{d.path}:{d.block or 'file'}")
def test_document_matches_its_schema(doc: object) -> None:
    assert GEN.stale([doc]) == [], "out of date: run python ros2_ws/gen_docs.py --write"


def test_a_drifted_document_is_found(tmp_path: object) -> None:
    """The check is not blind: a table with one default changed is reported."""
    plant = next(d for d in GEN.DOCS if d.block == "plant_node parameters")
    text = (WORKSPACE.repo / plant.path).read_text(encoding="utf-8")
    drifted = text.replace(
        "| `engine.max_power_kw` | `75.0` |", "| `engine.max_power_kw` | `80.0` |"
    )
    assert drifted != text
    assert plant.expected(drifted) == text
