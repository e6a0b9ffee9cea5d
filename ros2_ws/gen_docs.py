"""Generated documents: each node's default parameter file and README table, from its schema.

    python ros2_ws/gen_docs.py           # check: exit 1 and name each file that drifted
    python ros2_ws/gen_docs.py --write   # regenerate them

Each entry of :data:`REGISTRY` names a schema's renderers and the files they produce; the golden
tests of the packages (e.g. ``src/mwm_hst_controller/test/test_params.py``) compare the shipped
files with the same functions.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mwm_common.schema import replace_block

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Entry:
    module: str  # the module that holds the renderers
    yaml_file: str  # relative to the repository root; '' = none
    yaml_fn: str  # module attribute: () -> str, the YAML text
    readme: str  # relative to the repository root
    block: str  # name of the generated block in the README
    table_fn: str  # module attribute (dotted): () -> str, the markdown table

    def _fn(self, name: str) -> Callable[[], str]:
        obj: Any = importlib.import_module(self.module)
        for part in name.split("."):  # a function of the module, or e.g. SCHEMA.markdown_table
            obj = getattr(obj, part)
        fn: Callable[[], str] = obj
        return fn

    def outputs(self) -> dict[Path, str]:
        """File -> its complete generated text."""
        out: dict[Path, str] = {}
        if self.yaml_file:
            out[ROOT / self.yaml_file] = self._fn(self.yaml_fn)()
        readme = ROOT / self.readme
        out[readme] = replace_block(
            readme.read_text(encoding="utf-8"), self.block, self._fn(self.table_fn)()
        )
        return out


REGISTRY: list[Entry] = [
    Entry(
        "mwm_hst_controller.control.params",
        "src/mwm_hst_controller/config/controller.yaml",
        "render_params_yaml",
        "src/mwm_hst_controller/README.md",
        "controller_node parameters",
        "SCHEMA.markdown_table",
    ),
    Entry(
        "mwm_can_bridge.params",
        "src/mwm_can_bridge/config/can_bridge.yaml",
        "render_params_yaml",
        "src/mwm_can_bridge/README.md",
        "can_bridge_node parameters",
        "SCHEMA.markdown_table",
    ),
]


def main(argv: list[str] | None = None) -> int:
    write = "--write" in (sys.argv[1:] if argv is None else argv)
    stale = []
    for entry in REGISTRY:
        for path, text in entry.outputs().items():
            if path.read_text(encoding="utf-8") != text:
                stale.append(path)
                if write:
                    path.write_text(text, encoding="utf-8")
    for path in stale:
        print(f"gen_docs: {'wrote' if write else 'out of date'}: {path.relative_to(ROOT)}")
    return 0 if write or not stale else 1


if __name__ == "__main__":
    sys.exit(main())
