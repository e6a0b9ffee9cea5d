"""mwm-graph --desk and the graph's desk node (no ROS process started)."""

from __future__ import annotations

import pytest
from mwm_desk.params import SCHEMA

from mwm_bringup.graph import DESK_NODE, DESK_PORT, DESK_PORT_PARAM, GraphConfig, graph_nodes
from mwm_bringup.run import main


def test_the_desk_replaces_the_driver_in_real_time() -> None:
    assert SCHEMA["desk_port"].default == DESK_PORT == 8080
    port = SCHEMA["desk_port"]
    assert (port.lo, port.hi) == (DESK_PORT_PARAM.lo, DESK_PORT_PARAM.hi) == (1, 65535)
    assert SCHEMA.node_name == DESK_NODE
    assert SCHEMA["desk_host"].default == "127.0.0.1"
    nodes = {n.name: n for n in graph_nodes(GraphConfig(scenario="none", lockstep=False,
                                                        desk=True, desk_port=8123))}  # fmt: skip
    assert list(nodes) == ["plant_node", "controller_node", "desk_node"]
    assert nodes["desk_node"].parameters == {"desk_port": 8123}
    with pytest.raises(ValueError, match="--real-time"):
        GraphConfig(scenario="none", desk=True)
    with pytest.raises(ValueError, match="replaces the scenario driver"):
        GraphConfig(scenario="mode_b", lockstep=False, desk=True)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--desk"], "add --real-time"),
        (["--desk-port", "8081", "--real-time", "--scenario", "mode_b"], "drop the scenario"),
        (
            ["--desk-port", "0", "--real-time"],
            "--desk-port 0: must be a whole number in [1, 65535]",
        ),
    ],
)
def test_desk_combinations_that_make_no_sense(
    args: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1
