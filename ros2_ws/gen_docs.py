"""Documents generated from the parameter schemas (and the main job's explanation of its
figures, from offline runs of the shipped Mode B): check them (default) or rewrite them.

    python ros2_ws/gen_docs.py           # exit 1 naming each file that drifted from its schema
    python ros2_ws/gen_docs.py --write   # regenerate them

Each entry of ``DOCS`` is one shipped file (a default parameter YAML) or one generated block of a
README (between ``<!-- generated: NAME -->`` and ``<!-- end generated: NAME -->``), with the
function that renders it from the schema. ``tests/test_generated_docs.py`` runs the check (the
packages' own golden tests compare with the same functions).
Needs the sourced workspace (the packages import as installed).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from mwm_common.schema import replace_block

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Doc:
    path: str
    """The file, relative to the repository root."""
    render: Callable[[], str]
    block: str = ""
    """The name of the README block; '' = the whole file."""

    def expected(self, current: str) -> str:
        text = self.render()
        return replace_block(current, self.block, text) if self.block else text


def _controller_yaml() -> str:
    from mwm_hst_controller.control.params import render_params_yaml

    return render_params_yaml()


def _controller_table() -> str:
    from mwm_hst_controller.control.params import SCHEMA

    return SCHEMA.markdown_table()


def _bridge_yaml() -> str:
    from mwm_can_bridge.params import render_params_yaml

    return render_params_yaml()


def _bridge_table() -> str:
    from mwm_can_bridge.params import SCHEMA

    return SCHEMA.markdown_table()


def _dtc_table() -> str:
    from mwm_can_bridge.j1939.dtc import markdown_table

    return markdown_table()


def _plant_yaml() -> str:
    from mwm_plant.physics.params import to_yaml

    return to_yaml()


def _plant_table() -> str:
    from mwm_plant.node_params import SCHEMA

    return SCHEMA.markdown_table()


def _driver_table() -> str:
    from mwm_cycles.driver_params import SCHEMA

    return SCHEMA.markdown_table()


def _recorder_table() -> str:
    from mwm_bringup.recorder_params import SCHEMA

    return SCHEMA.markdown_table()


def _desk_table() -> str:
    from mwm_desk.params import SCHEMA

    return SCHEMA.markdown_table()


def _fault_catalogue() -> str:
    from mwm_common.faults import markdown_table

    return markdown_table()


def _health_table() -> str:
    from mwm_bringup.health import markdown_table

    return markdown_table()


def _scenario_fault_keys() -> str:
    from mwm_cycles.cycles.scenario_faults import markdown_keys

    return markdown_keys()


def _expect_keys() -> str:
    from mwm_cycles.cycles.expect import markdown_keys

    return markdown_keys()


def _plot_signals() -> str:
    from mwm_cycles.cycles.plots import markdown_signals

    return markdown_signals()


def _replay_keys() -> str:
    from mwm_cycles.cycles.replay import markdown_keys

    return markdown_keys()


def _foxglove_table() -> str:
    from mwm_foxglove.params import SCHEMA

    return SCHEMA.markdown_table()


def _foxglove_layout(kind: str) -> Callable[[], str]:
    def render() -> str:
        from mwm_foxglove.layouts import render as layout

        return layout(kind)

    return render


def _explain_mode_b() -> str:
    from mwm_cycles.cycles.explain import shipped_text

    return shipped_text("mode_b")


DOCS: list[Doc] = [
    Doc("src/mwm_hst_controller/config/controller.yaml", _controller_yaml),
    Doc("src/mwm_hst_controller/README.md", _controller_table, "controller_node parameters"),
    Doc("src/mwm_can_bridge/config/can_bridge.yaml", _bridge_yaml),
    Doc("src/mwm_can_bridge/README.md", _bridge_table, "can_bridge_node parameters"),
    Doc("src/mwm_can_bridge/README.md", _dtc_table, "DTC table"),
    Doc("src/mwm_plant/mwm_plant/config/plant.yaml", _plant_yaml),
    Doc("src/mwm_plant/README.md", _plant_table, "plant_node parameters"),
    Doc("src/mwm_cycles/README.md", _driver_table, "driver_node parameters"),
    Doc("src/mwm_cycles/README.md", _fault_catalogue, "fault catalogue"),
    Doc("src/mwm_cycles/README.md", _scenario_fault_keys, "scenario fault keys"),
    Doc("src/mwm_cycles/README.md", _expect_keys, "expect keys"),
    Doc("src/mwm_cycles/README.md", _replay_keys, "replay keys"),
    Doc("src/mwm_cycles/README.md", _plot_signals, "plot signals"),
    Doc("src/mwm_bringup/README.md", _recorder_table, "recorder_node parameters"),
    Doc("src/mwm_bringup/README.md", _health_table, "health bounds"),
    Doc("src/mwm_foxglove/README.md", _foxglove_table, "foxglove_node parameters"),
    Doc("src/mwm_foxglove/layouts/mwm_live.json", _foxglove_layout("live")),
    Doc("src/mwm_foxglove/layouts/mwm_recording.json", _foxglove_layout("recording")),
    Doc("src/mwm_desk/README.md", _desk_table, "desk_node parameters"),
    Doc("README.md", _explain_mode_b, "main job explanation"),
    Doc("src/mwm_cycles/README.md", _explain_mode_b, "main job explanation"),
]


def stale(docs: list[Doc] = DOCS) -> list[str]:
    """The files (with the block) that differ from what their schema generates."""
    out = []
    for doc in docs:
        current = (ROOT / doc.path).read_text(encoding="utf-8")
        if doc.expected(current) != current:
            out.append(doc.path + (f" (block '{doc.block}')" if doc.block else ""))
    return out


def write(docs: list[Doc] = DOCS) -> list[str]:
    """Regenerate every document; the paths rewritten."""
    out = []
    for doc in docs:
        path = ROOT / doc.path
        current = path.read_text(encoding="utf-8")
        new = doc.expected(current)
        if new != current:
            path.write_text(new, encoding="utf-8")
            out.append(doc.path)
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args == ["--write"]:
        for path in write():
            print(f"written: {path}")
        return 0
    if args:
        print("usage: python ros2_ws/gen_docs.py [--write]", file=sys.stderr)
        return 2
    drifted = stale()
    for path in drifted:
        print(f"out of date: {path} (run python ros2_ws/gen_docs.py --write)", file=sys.stderr)
    return 1 if drifted else 0


if __name__ == "__main__":
    sys.exit(main())
