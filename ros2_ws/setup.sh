#!/usr/bin/env bash
# ros2_ws/setup.sh: the one set-up entry point of the mwm-hil workspace.
#
#   bash ros2_ws/setup.sh            # set up (or bring up to date) and build
#   source ros2_ws/install/setup.bash
#
# Idempotent and fast when nothing changed: every step is skipped when its stamp matches.
#
# Two modes (MWM_ROS=auto|wheels|system, default auto):
#   wheels  no ROS on the machine: ROS 2 Jazzy comes from the PyPI wheels `ros-jazzy-*` into the
#           venv ros2_ws/.venv, built from the pinned ros2_ws/requirements.txt.
#   system  a stock ROS 2 Jazzy (/opt/ros/jazzy, or ROS_DISTRO=jazzy already sourced): that ROS is
#           used; the venv (--system-site-packages, on the system python3) holds only the non-ROS
#           Python packages of requirements.txt.
#
# The venv prefix carries a local_setup.sh/.bash that exports the workspace environment; it is on
# AMENT_PREFIX_PATH while colcon builds, so colcon chains it into ros2_ws/install/setup.bash.
#
# Other knobs: MWM_PYTHON (interpreter for the venv), MWM_FORCE=1 (redo every step),
# MWM_COLCON_ARGS (extra arguments appended to `colcon build`, e.g. "--packages-select mwm_plant").
set -euo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(dirname "$WS")"
VENV="$WS/.venv"
REQ="$WS/requirements.txt"
PROFILE="$WS/fastdds_profile.xml"
INSTALL="$WS/install"
FORCE="${MWM_FORCE:-0}"

log() { printf '[setup.sh] %s\n' "$*" >&2; }
die() { log "ERROR: $*"; exit 1; }
sha() { sha256sum | cut -d' ' -f1; }
t_start=$(date +%s.%N)
elapsed() { awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'; }

# one set-up at a time per workspace (several shells or engineers may run it on the same tree)
exec 9>"$WS/.setup.lock"
if ! flock -n 9; then
    log "another setup.sh is running on this workspace: waiting for it"
    flock 9
fi

# ---------------------------------------------------------------------------------------------
# 1. Mode
# ---------------------------------------------------------------------------------------------
mode="${MWM_ROS:-auto}"
if [ "$mode" = auto ]; then
    # MWM_ROS_SOURCE=wheels is exported by our own environment: a shell that sourced this
    # workspace's install/setup.bash has ROS_DISTRO=jazzy but no system ROS.
    if [ -f /opt/ros/jazzy/setup.bash ] ||
        { [ "${ROS_DISTRO:-}" = jazzy ] && [ "${MWM_ROS_SOURCE:-}" != wheels ]; }; then
        mode=system
    else
        mode=wheels
    fi
fi
case "$mode" in wheels | system) ;; *) die "MWM_ROS must be auto, wheels or system (got '$mode')" ;; esac

if [ "$mode" = system ] && [ "${ROS_DISTRO:-}" != jazzy ]; then
    [ -f /opt/ros/jazzy/setup.bash ] || die "MWM_ROS=system but no /opt/ros/jazzy/setup.bash"
    set +u
    # shellcheck disable=SC1091
    . /opt/ros/jazzy/setup.bash
    set -u
fi
log "mode: $mode (ROS 2 Jazzy from $([ "$mode" = wheels ] && echo "PyPI wheels in $VENV" || echo "the system"))"

# ---------------------------------------------------------------------------------------------
# 2. Python venv
# ---------------------------------------------------------------------------------------------
pick_python() {
    if [ -n "${MWM_PYTHON:-}" ]; then
        echo "$MWM_PYTHON"
        return
    fi
    if [ "$mode" = system ]; then
        # the interpreter the system ROS was built for: Debian/Ubuntu's for /opt/ros/jazzy,
        # else (a ROS sourced from elsewhere, e.g. conda) the python3 on PATH
        case "${AMENT_PREFIX_PATH:-}" in
        */opt/ros/jazzy*) if [ -x /usr/bin/python3 ]; then echo /usr/bin/python3; return; fi ;;
        esac
        command -v python3
        return
    fi
    local c
    for c in python3.11 python3.12 python3; do
        if command -v "$c" >/dev/null 2>&1 &&
            "$c" -c 'import sys; sys.exit(sys.version_info[:2] not in ((3, 11), (3, 12)))' 2>/dev/null; then
            command -v "$c"
            return
        fi
    done
    die "the ros-jazzy-* wheels need CPython 3.11 or 3.12 (set MWM_PYTHON)"
}

# a usable venv of this mode; its interpreter must still exist (a venv links to it)
venv_ok() {
    [ -f "$VENV/.mwm-mode" ] && [ "$(cat "$VENV/.mwm-mode")" = "$mode" ] &&
        [ -x "$VENV/bin/python" ] && [ -e "$(readlink -f "$VENV/bin/python")" ]
}

if [ "$FORCE" = 1 ] || ! venv_ok; then
    PY="$(pick_python)"
    log "creating venv $VENV with $PY ($("$PY" --version 2>&1))"
    rm -rf "$VENV"
    if [ "$mode" = system ]; then
        "$PY" -m venv --system-site-packages "$VENV"
    else
        "$PY" -m venv "$VENV"
    fi
    echo "$mode" >"$VENV/.mwm-mode"
fi
VPY="$VENV/bin/python"

# ---------------------------------------------------------------------------------------------
# 3. pip install the pinned requirements (skipped when the stamp of requirements.txt matches)
# ---------------------------------------------------------------------------------------------
req_stamp="$VENV/.mwm-requirements.sha256"
req_hash="$({ cat "$REQ"; echo "mode=$mode"; } | sha)"
if [ "$FORCE" = 1 ] || [ ! -f "$req_stamp" ] || [ "$(cat "$req_stamp")" != "$req_hash" ]; then
    t_pip=$(date +%s)
    pip_args=(--disable-pip-version-check --no-input --progress-bar off -q)
    if [ "$mode" = wheels ]; then
        req_file="$REQ"
        constraints=()
    else
        # the system ROS brings ROS itself, numpy, PyYAML and setuptools (its C extensions are
        # built against the system numpy: keep that one)
        req_file="$VENV/requirements-system.txt"
        grep -v -i -E '^[[:space:]]*(ros-jazzy-|numpy==|pyyaml==|setuptools==)' "$REQ" >"$req_file"
        np_version="$("$VPY" -c 'import numpy; print(numpy.__version__)' 2>/dev/null || true)"
        constraints=()
        if [ -n "$np_version" ]; then
            echo "numpy==$np_version" >"$VENV/constraints-system.txt"
            constraints=(-c "$VENV/constraints-system.txt")
        fi
    fi
    log "pip install -r $(basename "$req_file") (log: $VENV/pip-install.log) ..."
    if ! "$VPY" -m pip install "${pip_args[@]}" -r "$req_file" ${constraints[@]+"${constraints[@]}"} \
        >"$VENV/pip-install.log" 2>&1; then
        # without this machine's notes about local index folders that do not exist
        grep -v -F 'is ignored: it is neither a file nor a directory' "$VENV/pip-install.log" >&2 || true
        die "pip install failed"
    fi
    echo "$req_hash" >"$req_stamp"
    log "pip install done in $(($(date +%s) - t_pip)) s"
fi

# ---------------------------------------------------------------------------------------------
# 4. Fix the wheels' CMake exports (wheels mode only)
#    share/*/cmake/export_*__rosidl_generator_pyExport.cmake hard-code the include paths of the
#    wheel build machine (/opt/python/cp3xx-cp3xx/...); point them at this venv's Python and numpy.
# ---------------------------------------------------------------------------------------------
if [ "$mode" = wheels ] &&
    grep -l -s -F '/opt/python/' "$VENV"/share/*/cmake/export_*__rosidl_generator_pyExport.cmake >/dev/null; then
    log "re-pointing /opt/python include paths in the rosidl_generator_py CMake exports"
    "$VPY" - "$VENV" <<'PY'
import glob
import os
import re
import sys
import sysconfig

import numpy

venv = sys.argv[1]
py_inc = sysconfig.get_paths()["include"]
np_inc = numpy.get_include()
if not os.path.isfile(os.path.join(py_inc, "Python.h")):
    sys.exit(f"Python headers missing: {py_inc}/Python.h (install the python3-dev package)")
pattern = os.path.join(venv, "share", "*", "cmake", "export_*__rosidl_generator_pyExport.cmake")
fixed = 0
for path in glob.glob(pattern):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    new = re.sub(r"/opt/python/[^;\"\s]*?/numpy/(?:_core|core)/include", np_inc, text)
    new = re.sub(r"/opt/python/cp3\d+-cp3\d+[^;\"\s]*/include/python3\.\d+", py_inc, new)
    if "/opt/python/" in new:
        sys.exit(f"unexpected /opt/python path left in {path}")
    if new != text:
        with open(path, "w", encoding="utf-8") as f:
            f.write(new)
        fixed += 1
print(f"[setup.sh] fixed {fixed} CMake export files (python: {py_inc}, numpy: {np_inc})")
PY
fi

# ---------------------------------------------------------------------------------------------
# 5. The environment script in the venv prefix (chained by colcon into install/setup.bash)
# ---------------------------------------------------------------------------------------------
write_if_changed() { # path content
    if [ ! -f "$1" ] || [ "$(cat "$1")" != "$2" ]; then
        printf '%s\n' "$2" >"$1"
        log "wrote $1"
    fi
}

# The template is POSIX sh, safe under `set -u`; @VENV@, @WS@, @PROFILE@ and @MODE@ are filled in.
read -r -d '' local_setup_head <<'EOF' || true
# Generated by ros2_ws/setup.sh (mode: @MODE@). Do not edit; re-run ros2_ws/setup.sh instead.
# POSIX sh, safe under `set -u`. Sourced by ros2_ws/install/setup.bash through colcon's prefix
# chain (this prefix was on AMENT_PREFIX_PATH when the workspace was built).
_mwm_venv='@VENV@'

# _mwm_prepend VAR DIR: put DIR first in the colon-separated list VAR, dropping other copies of it
_mwm_prepend() {
    eval "_mwm_old=\${$1:-}"
    _mwm_new="$2"
    _mwm_ifs="$IFS"
    IFS=:
    for _mwm_p in $_mwm_old; do
        if [ -n "$_mwm_p" ] && [ "$_mwm_p" != "$2" ]; then _mwm_new="$_mwm_new:$_mwm_p"; fi
    done
    IFS="$_mwm_ifs"
    eval "export $1=\"\$_mwm_new\""
}

# the venv: its python is the python/python3 on PATH
export VIRTUAL_ENV="$_mwm_venv"
_mwm_prepend PATH "$_mwm_venv/bin"
_mwm_prepend AMENT_PREFIX_PATH "$_mwm_venv"
EOF
read -r -d '' local_setup_wheels <<'EOF' || true
# ROS 2 Jazzy from the ros-jazzy-* wheels: this prefix is the ROS underlay
export ROS_VERSION=2
export ROS_PYTHON_VERSION=3
export ROS_DISTRO=jazzy
export MWM_ROS_SOURCE=wheels
_mwm_prepend CMAKE_PREFIX_PATH "$_mwm_venv"
# shared libraries of the wheels: the prefix lib/ and the auditwheel folders ros_*.libs (the
# list ros_wheels_bootstrapper computes; with it set here, Python processes skip its re-exec)
for _mwm_d in "$_mwm_venv"/lib/python3.*/site-packages/ros_*.libs; do
    if [ -d "$_mwm_d" ]; then _mwm_prepend LD_LIBRARY_PATH "$_mwm_d"; fi
done
_mwm_prepend LD_LIBRARY_PATH "$_mwm_venv/lib"
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
EOF
read -r -d '' local_setup_system <<'EOF' || true
# a stock ROS 2 Jazzy (sourced before this file) provides ROS itself
export MWM_ROS_SOURCE=system
EOF
read -r -d '' local_setup_tail <<'EOF' || true
# DDS stays on this machine (MWM_DISCOVERY_RANGE=SUBNET before sourcing for a real HIL network)
export ROS_AUTOMATIC_DISCOVERY_RANGE="${MWM_DISCOVERY_RANGE:-LOCALHOST}"
# Fast DDS discovery profile: 30 initial announcements, 100 ms apart
export FASTRTPS_DEFAULT_PROFILES_FILE="${MWM_FASTDDS_PROFILE:-@PROFILE@}"
export MWM_WS='@WS@'

unset _mwm_venv _mwm_old _mwm_new _mwm_ifs _mwm_p _mwm_d
unset -f _mwm_prepend
EOF
if [ "$mode" = wheels ]; then local_setup_mid="$local_setup_wheels"; else local_setup_mid="$local_setup_system"; fi
local_setup_sh="$local_setup_head

$local_setup_mid

$local_setup_tail"
local_setup_sh="${local_setup_sh//@VENV@/$VENV}"
local_setup_sh="${local_setup_sh//@WS@/$WS}"
local_setup_sh="${local_setup_sh//@PROFILE@/$PROFILE}"
local_setup_sh="${local_setup_sh//@MODE@/$mode}"

write_if_changed "$VENV/local_setup.sh" "$local_setup_sh"
for sh in bash zsh; do
    write_if_changed "$VENV/local_setup.$sh" "# Generated by ros2_ws/setup.sh. Do not edit.
. '$VENV/local_setup.sh'"
done

# ---------------------------------------------------------------------------------------------
# 6. colcon build (skipped when the hash of src/ and of the set-up matches the last build)
# ---------------------------------------------------------------------------------------------
cd "$ROOT"
colcon_args=(build --base-paths src --build-base "$WS/build" --install-base "$INSTALL")
if [ -n "${MWM_COLCON_ARGS:-}" ]; then
    # shellcheck disable=SC2206
    colcon_args+=(${MWM_COLCON_ARGS})
fi
# last: --cmake-args takes every argument after it
colcon_args+=(--cmake-args -DPython3_EXECUTABLE="$VPY" -DBUILD_TESTING=OFF)

build_hash() {
    {
        # package test/ folders are not installed: editing tests needs no rebuild
        find src -type f ! -path 'src/*/test/*' ! -path '*/__pycache__/*' ! -name '*.pyc' \
            ! -path '*.egg-info/*' ! -path '*/.pytest_cache/*' ! -path '*/.mypy_cache/*' \
            ! -path '*/.ruff_cache/*' ! -path '*/.hypothesis/*' \
            -print0 | LC_ALL=C sort -z | xargs -0 -r sha256sum
        printf '%s\n' "mode=$mode" "venv=$VENV" "req=$req_hash" "${colcon_args[@]}"
        sha256sum "$WS/setup.sh" "$VENV/local_setup.sh"
    } | sha
}
build_stamp="$INSTALL/.mwm-build.sha256"
b_hash="$(build_hash)"
if [ "$FORCE" = 1 ] || [ ! -f "$INSTALL/setup.bash" ] || [ ! -f "$build_stamp" ] ||
    [ "$(cat "$build_stamp")" != "$b_hash" ]; then
    t_build=$(date +%s)
    set +u
    # shellcheck disable=SC1091
    . "$VENV/local_setup.sh"
    set -u
    rm -f "$build_stamp"
    # colcon runs on the venv's interpreter (in system mode colcon may come from the system), so
    # the console scripts it installs start the venv's python
    "$VPY" -c 'import colcon_core' 2>/dev/null || die "colcon is not installed (colcon-common-extensions)"
    log "colcon ${colcon_args[*]}"
    # byte-compile the installed Python (this machine exports PYTHONDONTWRITEBYTECODE=1)
    env -u PYTHONDONTWRITEBYTECODE COLCON_LOG_PATH="$WS/log" \
        COLCON_EXTENSION_BLOCKLIST="colcon_core.event_handler.desktop_notification" \
        "$VPY" -c 'import sys; from colcon_core.command import main; sys.exit(main())' \
        "${colcon_args[@]}" </dev/null
    echo "$b_hash" >"$build_stamp"
    log "colcon build done in $(($(date +%s) - t_build)) s"
else
    log "build up to date (src/ unchanged since the last build)"
fi

log "ready in $(elapsed) s: source ros2_ws/install/setup.bash"
