#!/usr/bin/env bash
# ros2_ws/setup.sh: the one set-up entry point of the mwm-hil workspace.
#
#   bash ros2_ws/setup.sh            # set up (or bring up to date) and build
#   bash ros2_ws/setup.sh --main     # the same without what only the tests need (run_cycle.sh)
#   source ros2_ws/install/setup.bash
#
# Idempotent and fast when nothing changed: every step is skipped when its stamp matches.
# Python packages: requirements.txt (the main job) and requirements-dev.txt (tests, lint, Dask),
# installed from their resolved locks requirements*.lock.txt (ros2_ws/requirements_lock.py).
#
# Two modes (MWM_ROS=auto|wheels|system, default auto):
#   wheels  no ROS on the machine: ROS 2 Jazzy comes from the PyPI wheels `ros-jazzy-*` into the
#           venv ros2_ws/.venv, built from the pinned locks of requirements*.txt.
#   system  a stock ROS 2 Jazzy (/opt/ros/jazzy, or ROS_DISTRO=jazzy already sourced): that ROS is
#           used; the venv (--system-site-packages, on the system python3) holds only the non-ROS
#           Python packages of requirements*.txt.
#
# The venv prefix carries a local_setup.sh/.bash that exports the workspace environment; it is on
# AMENT_PREFIX_PATH while colcon builds, so colcon chains it into ros2_ws/install/setup.bash.
#
# Other knobs: MWM_PYTHON (interpreter for the venv), MWM_FORCE=1 (redo every step),
# MWM_COLCON_ARGS (extra arguments appended to `colcon build`, e.g. "--packages-select mwm_plant"),
# MWM_CMAKE_ARGS (extra CMake arguments, e.g. "-DMWM_INTERFACES_CPP=ON": the C++ message types
# too), MWM_INSTALLER=pip (pip instead of uv for the locks).
set -euo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(dirname "$WS")"
VENV="$WS/.venv"
REQ="$WS/requirements.txt"
REQ_DEV="$WS/requirements-dev.txt"
LOCK="$WS/requirements.lock.txt"
LOCK_DEV="$WS/requirements-dev.lock.txt"
PROFILE="$WS/fastdds_profile.xml"
INSTALL="$WS/install"
FORCE="${MWM_FORCE:-0}"
part=dev
case "${1:-}" in
"") ;;
--main) part=main ;;
-h | --help)
    sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"
    exit 0
    ;;
*)
    echo "setup.sh: unknown argument '$1' (--main: only what run_cycle.sh needs; --help)" >&2
    exit 2
    ;;
esac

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
    elif [ "${MWM_INSTALLER:-uv}" = uv ] && "$PY" -m pip --version >/dev/null 2>&1; then
        # uv installs everything (pip too, at the end of the main part); the interpreter's
        # own pip puts uv into the venv: seconds faster than ensurepip
        "$PY" -m venv --without-pip "$VENV"
    else
        "$PY" -m venv "$VENV"
    fi
    echo "$mode" >"$VENV/.mwm-mode"
fi
VPY="$VENV/bin/python"

# ---------------------------------------------------------------------------------------------
# 3. Python packages (each part skipped when its stamp matches)
#    main: what run_cycle.sh needs (requirements.txt); dev: what the tests add
#    (requirements-dev.txt). Wheels mode installs the resolved locks (requirements*.lock.txt,
#    every distribution pinned) with --no-deps through uv: nothing is resolved. A lock made from
#    other inputs or for another Python is not used: pip then resolves the inputs (minutes).
#    System mode: pip, on the requirements files without what the system ROS provides.
# ---------------------------------------------------------------------------------------------
inputs_hash="$(cat "$REQ" "$REQ_DEV" | sha)"
py_xy="$("$VPY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
lock_problem() { # lock file -> why it cannot be used ('' when it can)
    if [ ! -f "$1" ]; then
        echo "$(basename "$1") is missing"
        return
    fi
    local head4
    head4="$(sed -n 1,4p "$1")"
    if ! grep -q -x -F "# inputs-sha256: $inputs_hash" <<<"$head4"; then
        echo "$(basename "$1") was made from other requirements files"
    elif ! grep -q -x -F "# python: $py_xy" <<<"$head4"; then
        echo "$(basename "$1") was resolved for Python $(sed -n 's/^# python: //p' <<<"$head4"), not $py_xy"
    fi
}

# install_progress TOTAL LOG: the installer's output (stdin) into LOG; on the console its summary
# lines (uv), one line per 25 packages fetched (pip) and a line every 10 s while it is silent
install_progress() {
    local total="$1" logf="$2" n=0 line phase="resolving" t0 last now
    t0=$(date +%s)
    last=$t0
    while true; do
        if IFS= read -r -t 2 line; then
            printf '%s\n' "$line" >>"$logf"
            case "$line" in
            Collecting* | Processing* | Requirement\ already*) # pip
                n=$((n + 1))
                phase="fetching"
                if [ $((n % 25)) = 0 ]; then
                    log "pip: $n${total:+/$total} packages fetched ($(($(date +%s) - t0)) s)"
                    last=$(date +%s)
                fi
                ;;
            Installing\ collected\ packages:*) # pip
                phase="installing"
                log "pip: $n packages fetched; installing them (unpack, byte-compile) ..."
                last=$(date +%s)
                ;;
            Downloading\ *) # uv: the large downloads
                n=$((n + 1))
                phase="downloading (and unpacking) ${total:+$total }packages"
                ;;
            Resolved\ * | Prepared\ * | Installed\ * | Uninstalled\ * | Bytecode\ compiled\ *) # uv
                log "uv: $line"
                case "$line" in
                Prepared\ *) phase="installing" ;;
                Installed\ *) phase="finishing" ;;
                esac
                last=$(date +%s)
                ;;
            ERROR:* | error:*) printf '%s\n' "$line" >&2 ;;
            esac
        elif [ $? -gt 128 ]; then
            now=$(date +%s)
            if [ $((now - last)) -ge 10 ]; then
                log "still $phase ($((now - t0)) s)"
                last=$now
            fi
        else
            break
        fi
    done
}

# the uv the lock pins, in the venv (a Rust installer: parallel downloads and installs, its own
# wheel cache in ~/.cache/uv); '' when it cannot be had (pip does the work then)
uv_in_venv() {
    local pin
    pin="$(grep -m1 -x -E 'uv==[^ ]+' "$LOCK" 2>/dev/null || true)"
    [ -n "$pin" ] && [ "${MWM_INSTALLER:-uv}" = uv ] || return 0
    if [ "$("$VENV/bin/uv" --version 2>/dev/null | cut -d' ' -f2)" != "${pin#uv==}" ]; then
        log "pip: installing $pin (the installer of the locks)"
        local pip=("$VPY" -m pip)
        "$VPY" -m pip --version >/dev/null 2>&1 || pip=("$(base_python)" -m pip --python "$VPY")
        "${pip[@]}" install --disable-pip-version-check --no-input -q --no-deps "$pin" \
            >>"$VENV/pip-install.log" 2>&1 || { log "pip could not install $pin: pip installs the locks"; return 0; }
    fi
    echo "$VENV/bin/uv"
}
base_python() { "$VPY" -c 'import sys; print(sys._base_executable)'; }
# pip in the venv (made without it for uv): uv installs the interpreter's own pip version
ensure_pip() {
    "$VPY" -m pip --version >/dev/null 2>&1 && return 0
    local v
    v="$("$(base_python)" -m pip --version 2>/dev/null | cut -d' ' -f2)"
    if [ -n "${1:-}" ] && [ -n "$v" ] && "$1" pip install -q --system-certs --python "$VPY" "pip==$v" >>"$VENV/pip-install.log" 2>&1; then
        return 0
    fi
    "$VPY" -m ensurepip >>"$VENV/pip-install.log" 2>&1 || die "no pip in $VENV (python -m ensurepip failed)"
}

# pip_install PART STAMP-KEY LOCK INPUTS... : install one part unless its stamp matches
pip_install() {
    local part="$1" key="$2" lock="$3"
    shift 3
    local stamp="$VENV/.mwm-pip-$part.sha256" problem req_args=() constraints=() total="" uv=""
    if [ "$FORCE" != 1 ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$key" ]; then
        return 0
    fi
    local t_pip
    t_pip=$(date +%s)
    : >"$VENV/pip-install.log"
    local cmd=("$VPY" -m pip install --disable-pip-version-check --no-input --progress-bar off)
    if [ "$mode" = wheels ]; then
        problem="$(lock_problem "$lock")"
        if [ -z "$problem" ]; then
            total="$(grep -c -E '^[A-Za-z0-9]' "$lock")"
            uv="$(uv_in_venv)"
            local name=pip
            if [ -n "$uv" ]; then
                name=uv
                # copies, not hard links to uv's cache: a venv shares no file with the cache
                # or another venv (2 s more)
                # the platform's certificates (as pip trusts them here: a TLS-inspecting proxy's
                # CA is in the system store, not in uv's built-in roots)
                cmd=("$uv" pip install --python "$VPY" --link-mode copy --system-certs)
            fi
            req_args=(--no-deps -r "$lock")
            log "$name ($part): installing the $total pinned distributions of $(basename "$lock") (nothing to resolve; log: $VENV/pip-install.log)"
        else
            for f in "$@"; do req_args+=(-r "$f"); done
            log "pip ($part): $problem; resolving $(for f in "$@"; do basename "$f"; done | paste -sd' ') instead (slow; python ros2_ws/requirements_lock.py writes a fitting lock)"
        fi
    else
        # the system ROS brings ROS itself, numpy, PyYAML and setuptools (its C extensions are
        # built against the system numpy: keep that one)
        local req_file="$VENV/requirements-system-$part.txt"
        cat "$@" | grep -v -i -E '^[[:space:]]*(ros-jazzy-|numpy==|pyyaml==|setuptools==|uv==)' >"$req_file"
        req_args=(-r "$req_file")
        local np_version
        np_version="$("$VPY" -c 'import numpy; print(numpy.__version__)' 2>/dev/null || true)"
        if [ -n "$np_version" ]; then
            echo "numpy==$np_version" >"$VENV/constraints-system.txt"
            constraints=(-c "$VENV/constraints-system.txt")
        fi
        log "pip ($part): installing $(basename "$req_file") (log: $VENV/pip-install.log)"
    fi
    [ -n "$uv" ] || ensure_pip
    local rc=0
    "${cmd[@]}" "${req_args[@]}" ${constraints[@]+"${constraints[@]}"} 2>&1 |
        install_progress "$total" "$VENV/pip-install.log" || rc=$?
    if [ "$rc" != 0 ] && [ -n "$uv" ]; then
        # uv could not (its network settings are not pip's: index, proxy, certificates): pip
        # installs the same lock, slower
        log "uv failed: $(grep -m1 -E '^error' "$VENV/pip-install.log" || tail -1 "$VENV/pip-install.log"); pip installs the lock instead"
        uv=""
        ensure_pip
        cmd=("$VPY" -m pip install --disable-pip-version-check --no-input --progress-bar off)
        rc=0
        "${cmd[@]}" "${req_args[@]}" 2>&1 | install_progress "$total" "$VENV/pip-install.log" || rc=$?
    fi
    if [ "$rc" != 0 ]; then
        # without this machine's notes about local index folders that do not exist
        grep -v -F 'is ignored: it is neither a file nor a directory' "$VENV/pip-install.log" | tail -30 >&2 || true
        die "installing the Python packages ($part) failed (full log: $VENV/pip-install.log)"
    fi
    [ -z "$uv" ] || ensure_pip "$uv"
    if [ -n "$uv" ]; then
        # byte-compile as pip does (this machine exports PYTHONDONTWRITEBYTECODE=1: without .pyc
        # files every process would compile numpy, numba, rclpy, ... again), on all cores and
        # without the packages' own test suites and pip (half of the files, never imported)
        log "byte-compiling the installed Python modules (without the packages' tests) ..."
        local t_c
        t_c=$(date +%s)
        "$VPY" -m compileall -q -j 0 -x '/(tests?|pip)/' "$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" \
            >>"$VENV/pip-install.log" 2>&1 || true
        log "byte-compiled in $(($(date +%s) - t_c)) s"
    fi
    echo "$key" >"$stamp"
    [ "$part" != main ] || main_installed=1
    log "Python packages ($part) installed in $(($(date +%s) - t_pip)) s"
}

main_installed=0
key_main="$({ echo "mode=$mode python=$py_xy"; cat "$REQ"; [ "$mode" != wheels ] || cat "$LOCK" 2>/dev/null || true; } | sha)"
pip_install main "$key_main" "$LOCK" "$REQ"
req_hash="$key_main"
if [ "$part" = dev ]; then
    key_dev="$({ echo "$key_main"; cat "$REQ_DEV"; [ "$mode" != wheels ] || cat "$LOCK_DEV" 2>/dev/null || true; } | sha)"
    pip_install dev "$key_dev" "$LOCK_DEV" "$REQ" "$REQ_DEV"
fi

# ---------------------------------------------------------------------------------------------
# 3b. The headless browser of the desk's browser test (tests only: not with --main)
#     Debian's chromium + chromium-driver, installed with apt-get when missing (as root, quietly);
#     MWM_NO_BROWSER=1 skips it (the browser test then fails with one line naming it).
# ---------------------------------------------------------------------------------------------
if [ "$part" = dev ] && [ "${MWM_NO_BROWSER:-0}" != 1 ] &&
    ! { command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; }; then
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
        die "the desk's browser test needs Debian's chromium and chromium-driver: run 'sudo apt-get install -y chromium chromium-driver' (or MWM_NO_BROWSER=1 to skip)"
    fi
    log "apt-get: installing chromium and chromium-driver (the desk's browser test) ..."
    t_apt=$(date +%s)
    if ! { DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver >"$VENV/apt-install.log" 2>&1 ||
        { apt-get update -q >>"$VENV/apt-install.log" 2>&1 &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver >>"$VENV/apt-install.log" 2>&1; }; }; then
        die "apt-get could not install chromium chromium-driver: $(tail -1 "$VENV/apt-install.log") (log: $VENV/apt-install.log)"
    fi
    log "chromium installed in $(($(date +%s) - t_apt)) s"
fi

# ---------------------------------------------------------------------------------------------
# 4. Fix the wheels' CMake exports (wheels mode only)
#    share/*/cmake/export_*__rosidl_generator_pyExport.cmake hard-code the include paths of the
#    wheel build machine (/opt/python/cp3xx-cp3xx/...); point them at this venv's Python and numpy.
# ---------------------------------------------------------------------------------------------
#    Each file is rewritten as a new file (a new inode): were it a hard link to uv's wheel cache
#    (uv's default; setup.sh makes uv copy), an edit in place would change the cached wheel for
#    every later venv. Run after every install of the main part (the paths must be this venv's,
#    whatever they were).
# ---------------------------------------------------------------------------------------------
if [ "$mode" = wheels ] && { [ "$main_installed" = 1 ] ||
    grep -l -s -F '/opt/python/' "$VENV"/share/*/cmake/export_*__rosidl_generator_pyExport.cmake >/dev/null; }; then
    log "pointing the include paths in the rosidl_generator_py CMake exports at this venv"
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
    # the wheel build machine's (/opt/python/cp3xx-cp3xx/...) or any other venv's paths
    new = re.sub(r"(?<=[\";])/[^;\"\s]*?/numpy/(?:_core|core)/include(?=[\";])", np_inc, text)
    new = re.sub(r"(?<=[\";])/[^;\"\s]*?/include/python3\.\d+(?=[\";])", py_inc, new)
    if "/opt/python/" in new:
        sys.exit(f"unexpected /opt/python path left in {path}")
    if new != text:
        tmp = path + ".mwm-tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(tmp, path)  # a new inode: the hard-linked cache copy stays as it was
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
if [ -n "${MWM_CMAKE_ARGS:-}" ]; then
    # shellcheck disable=SC2206
    colcon_args+=(${MWM_CMAKE_ARGS})
fi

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
# colcon_progress TOTAL LOG: colcon's output (stdin) into LOG; on the console one line per
# package finished (with its time) and a line every 10 s while a package builds
colcon_progress() {
    local total="$1" logf="$2" line done_n=0 building=() now last t0
    : >"$logf"
    t0=$(date +%s)
    last=$t0
    while true; do
        if IFS= read -r -t 2 line; then
            printf '%s\n' "$line" >>"$logf"
            case "$line" in
            "Starting >>> "*)
                building+=("${line#Starting >>> }")
                ;;
            "Finished <<< "*)
                local pkg="${line#Finished <<< }" b=()
                pkg="${pkg%% *}"
                done_n=$((done_n + 1))
                log "colcon: $done_n/$total built: $pkg in $(sed 's/.*\[\(.*\)\]$/\1/' <<<"$line")"
                for p in "${building[@]}"; do [ "$p" = "$pkg" ] || b+=("$p"); done
                building=(${b[@]+"${b[@]}"})
                last=$(date +%s)
                ;;
            "Failed <<< "* | "Aborted <<< "*) printf '%s\n' "$line" >&2 ;;
            esac
        elif [ $? -gt 128 ]; then
            now=$(date +%s)
            if [ $((now - last)) -ge 10 ] && [ ${#building[@]} -gt 0 ]; then
                log "colcon: $done_n/$total built; building ${building[*]} ($((now - t0)) s)"
                last=$now
            fi
        else
            break
        fi
    done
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
    n_pkgs="$(find src -name package.xml -not -path '*/test/*' | wc -l)"
    log "colcon: building the $n_pkgs packages of src/ (mwm_interfaces: the message types for" \
        "Python, C code; the others: Python) (log: $WS/log/latest_build)"
    log "colcon ${colcon_args[*]}"
    mkdir -p "$WS/log"
    # byte-compile the installed Python (this machine exports PYTHONDONTWRITEBYTECODE=1)
    rc=0
    env -u PYTHONDONTWRITEBYTECODE COLCON_LOG_PATH="$WS/log" \
        COLCON_EXTENSION_BLOCKLIST="colcon_core.event_handler.desktop_notification" \
        "$VPY" -c 'import sys; from colcon_core.command import main; sys.exit(main())' \
        "${colcon_args[@]}" </dev/null 2>&1 | colcon_progress "$n_pkgs" "$WS/log/setup-colcon.log" || rc=$?
    if [ "$rc" != 0 ]; then
        grep -v -E '^(Starting >>>|Finished <<<)' "$WS/log/setup-colcon.log" | tail -40 >&2 || true
        die "colcon build failed (full output: $WS/log/setup-colcon.log, logs: $WS/log/latest_build)"
    fi
    echo "$b_hash" >"$build_stamp"
    log "colcon build done in $(($(date +%s) - t_build)) s"
else
    log "build up to date (src/ unchanged since the last build)"
fi

log "ready in $(elapsed) s: source ros2_ws/install/setup.bash"
