#!/usr/bin/env bash
# ros2_ws/test.sh [PYTEST ARGS...]: the project's test command (README; .ci/run calls it).
#
# 1. bash ros2_ws/setup.sh: sets up from nothing (venv, build) or brings the workspace up to date
# 2. sources ros2_ws/install/setup.bash
# 3. ruff check, ruff format --check (src, tests), mypy (the cores listed in pyproject.toml)
# 4. python -m pytest over tests/ and src/*/test (extra arguments go to pytest)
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

echo "=== pytest"
set +e
python -m pytest -p no:cacheprovider -ra --durations=15 "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "test.sh: pytest collected no tests: that counts as a failure"
fi
if [ "${#failed[@]}" -gt 0 ]; then
    echo "test.sh: FAILED: ${failed[*]}"
    exit 1
fi
exit "$rc"
