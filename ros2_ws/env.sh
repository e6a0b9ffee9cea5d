# shellcheck shell=bash
# source ros2_ws/env.sh
#
# Sources ros2_ws/install/setup.bash (built by `bash ros2_ws/setup.sh`) safely from shells and
# scripts that use `set -u` (colcon's setup scripts read unset variables): nounset is switched off
# while sourcing and restored afterwards.
_mwm_env_nounset=0
case $- in *u*) _mwm_env_nounset=1 ;; esac
set +u
_mwm_env_ws="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ -f "$_mwm_env_ws/install/setup.bash" ]; then
    # shellcheck disable=SC1091
    . "$_mwm_env_ws/install/setup.bash"
    _mwm_env_rc=0
else
    echo "env.sh: $_mwm_env_ws/install/setup.bash is missing: run 'bash ros2_ws/setup.sh' first" >&2
    _mwm_env_rc=1
fi
if [ "$_mwm_env_nounset" = 1 ]; then set -u; fi
unset _mwm_env_nounset _mwm_env_ws
# shellcheck disable=SC2317
return "$_mwm_env_rc" 2>/dev/null || exit "$_mwm_env_rc"
