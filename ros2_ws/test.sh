#!/usr/bin/env bash
# ros2_ws/test.sh [PYTEST ARGS...]: the project's test command (README; .ci/run calls it).
#
# 1. bash ros2_ws/setup.sh: sets up from nothing (venv, build) or brings the workspace up to date
# 2. sources ros2_ws/install/setup.bash
# 3. ruff check, ruff format --check (src, tests), mypy (the cores listed in pyproject.toml)
# 4. python -m pytest over tests/ and src/*/test, the real-time and the deterministic tests side
#    by side (see below); extra arguments: one pytest run of what they name
# Exits non-zero when any step fails; pytest's "no tests collected" (exit 5) is a failure too.
set -euo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(dirname "$WS")"
cd "$ROOT"

bash "$WS/setup.sh"

set +u
# shellcheck disable=SC1091
. "$WS/install/setup.bash"
set -u

py="$(command -v python)"
if [ "$py" != "$WS/.venv/bin/python" ]; then
    echo "test.sh: python on PATH is $py, not the workspace venv's" >&2
    exit 1
fi

failed=()
step() { # name command...
    local name="$1"
    shift
    echo "=== $name: $*"
    if "$@"; then
        echo "--- $name: ok"
    else
        echo "--- $name: FAILED"
        failed+=("$name")
    fi
}

lint_paths=(src)
if [ -d tests ]; then lint_paths+=(tests); fi
step "ruff check" ruff check "${lint_paths[@]}"
step "ruff format" ruff format --check "${lint_paths[@]}"

# mypy over the configured cores that exist so far
mapfile -t mypy_targets < <(python - <<'PY'
import os
import tomllib

with open("pyproject.toml", "rb") as f:
    files = tomllib.load(f)["tool"]["mypy"]["files"]
for path in files:
    if os.path.exists(path):
        print(path)
PY
)
if [ "${#mypy_targets[@]}" -gt 0 ]; then
    step "mypy" mypy "${mypy_targets[@]}"
else
    echo "=== mypy: none of the paths in [tool.mypy] files exists yet: skipped"
fi

if [ "${#failed[@]}" -gt 0 ]; then
    echo "test.sh: FAILED before pytest: ${failed[*]}"
fi

# pytest. With arguments: one run of what they name. Without: two runs side by side, so that
# the deterministic tests use the CPU that the real-time tests leave idle (they mostly wait on
# the wall clock):
#   real time (in front, normal priority): every test whose result depends on wall-clock timing
#     (nodes in real time, the CAN hub, signals, timeouts);
#   deterministic (beside it, nice 19, so that it never takes CPU the real-time tests need):
#     offline tests and lockstep graphs, whose results do not depend on timing (a starved one
#     only runs longer: its per-test timeout is 600 s instead of 120 s).
# A test file is deterministic unless listed in REALTIME_SRC or under tests/ and not in
# DETERMINISTIC_TESTS. Both runs must pass; "no tests collected" (exit 5) is a failure.
REALTIME_SRC=(
    src/mwm_bringup/test/test_analysis_health.py
    src/mwm_bringup/test/test_graph_spec.py
    src/mwm_bringup/test/test_recording.py
    src/mwm_bringup/test/test_testbench.py
    src/mwm_can_bridge/test/test_bus.py
    src/mwm_common/test/test_node_main.py
    src/mwm_common/test/test_shutdown.py
    src/mwm_hst_controller/test/test_benchmark_smoke.py
    src/mwm_plant/test/test_energy_and_stability.py
)
DETERMINISTIC_TESTS=(
    tests/test_generated_docs.py
    tests/test_graph_cycle.py
    tests/test_graph_lockstep.py
    tests/test_graph_namespaces.py
    tests/test_graph_restart.py
    tests/test_machine_facts.py
    tests/test_plant_config.py
    tests/test_plant_faults_live.py
    tests/test_plant_lockstep.py
    tests/test_rec_config.py
    tests/test_workspace.py
)
contains() { # needle haystack...
    local n="$1"
    shift
    for x in "$@"; do [ "$x" = "$n" ] && return 0; done
    return 1
}
pytest_rc() { # code name: 5 (no tests) counts as a failure
    if [ "$1" -eq 5 ]; then
        echo "test.sh: pytest ($2) collected no tests: that counts as a failure"
        return 1
    fi
    return "$1"
}

echo "=== pytest"
set +e
if [ "$#" -gt 0 ]; then
    python -m pytest -p no:cacheprovider -ra --durations=15 "$@"
    pytest_rc "$?" "arguments"
    rc=$?
else
    realtime=()
    deterministic=()
    for f in tests/test_*.py src/*/test/test_*.py; do
        if { [[ "$f" == tests/* ]] && ! contains "$f" "${DETERMINISTIC_TESTS[@]}"; } ||
            contains "$f" "${REALTIME_SRC[@]}"; then
            realtime+=("$f")
        else
            deterministic+=("$f")
        fi
    done
    det_log="$(mktemp -t mwm-pytest-deterministic.XXXXXX)"
    echo "=== pytest (deterministic, ${#deterministic[@]} files, nice 19, beside; output at the end)"
    nice -n 19 python -m pytest -p no:cacheprovider -ra --durations=10 -o timeout=600 \
        "${deterministic[@]}" >"$det_log" 2>&1 &
    det_pid=$!
    echo "=== pytest (real time, ${#realtime[@]} files)"
    python -m pytest -p no:cacheprovider -ra --durations=15 "${realtime[@]}"
    pytest_rc "$?" "real time"
    rc_rt=$?
    wait "$det_pid"
    pytest_rc "$?" "deterministic"
    rc_det=$?
    echo "=== pytest (deterministic) output"
    cat "$det_log"
    rm -f "$det_log"
    echo "test.sh: pytest real time exit $rc_rt, deterministic exit $rc_det"
    rc=$((rc_rt != 0 ? rc_rt : rc_det))
fi
set -e
if [ "${#failed[@]}" -gt 0 ]; then
    echo "test.sh: FAILED: ${failed[*]}"
    exit 1
fi
exit "$rc"
