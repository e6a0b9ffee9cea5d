#!/usr/bin/env bash
# The main job: set up from nothing (under a minute the first time), then run a working cycle
# through the live ROS 2 node graph (plant_node, controller_node, driver_node, recorder_node) in the
# deterministic sim-time lockstep, record it as a rosbag2 (MCAP) folder and print the analysis.
#
#   bash ros2_ws/run_cycle.sh [SCENARIO] [MODE...]     default: mode_b normal optimal
#
# SCENARIO is a shipped scenario name (mwm-sim list) or a scenario file; MODE is normal or
# optimal (each runs the cycle once). Results go to out/live/<scenario>-<mode>/: bag/,
# bag/analysis/{summary.json,timeseries.csv,plots/*.png}, driver_summary.json, logs/.
# The arguments are checked before anything is set up or created (a scenario file's contents
# right after the set-up, before any run): a wrong one is one line naming it and what is
# allowed, exit code 2. A node that fails fails the run (mwm-graph prints
# its last output lines), and so does this script, with that node's exit code.
set -eo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
# the shipped scenarios, as `mwm-sim list` finds them before the workspace is built
shipped="$repo/src/mwm_cycles/scenarios"
# mwm_bringup.graph.DRIVE_MODES (tests/test_run_cycle_args.py keeps the two equal)
drive_modes=(normal optimal)

usage() {
  sed -n '2,/^set -eo/{/^set -eo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"
}
user_error() {
  echo "run_cycle.sh: $*" >&2
  exit 2
}
join() { # the arguments as "a, b, c"
  local IFS=,
  local s="$*"
  echo "${s//,/, }"
}
shipped_names() {
  local f names=()
  for f in "$shipped"/*.yaml "$shipped"/*.yml; do
    [ -f "$f" ] && names+=("$(basename "${f%.*}")")
  done
  join "${names[@]}"
}

case "${1:-}" in
-h | --help)
  usage
  exit 0
  ;;
-*) user_error "unknown option '$1' (usage: bash ros2_ws/run_cycle.sh [SCENARIO] [MODE...]; --help)" ;;
esac
scenario="${1:-mode_b}"
shift || true
modes=("$@")
[ ${#modes[@]} -gt 0 ] || modes=("${drive_modes[@]}")
# the scenario as mwm_cycles.cycles.scenario.resolve finds it: a file, or a shipped name
if [ ! -f "$scenario" ] && [ ! -f "$shipped/$scenario.yaml" ] && [ ! -f "$shipped/$scenario" ]; then
  user_error "no scenario '$scenario' (a scenario file, or one of: $(shipped_names))"
fi
seen=" "
for mode in "${modes[@]}"; do
  case " ${drive_modes[*]} " in
  *" $mode "*) ;;
  *) user_error "no drive mode '$mode' (MODE is one of: $(join "${drive_modes[@]}"))" ;;
  esac
  case "$seen" in *" $mode "*) user_error "drive mode '$mode' given twice" ;; esac
  seen="$seen$mode "
done

# only what the main job needs (bash ros2_ws/setup.sh or test.sh adds what the tests need)
bash "$here/setup.sh" --main
set +u
# shellcheck disable=SC1091
source "$here/install/setup.bash"
set -u
# a scenario file's contents, now that the packages are installed: before any run or folder
problem="$(python -c 'import sys
from mwm_cycles.cycles.scenario import ScenarioError, load_scenario
try:
    load_scenario(sys.argv[1])
except (ScenarioError, OSError, ValueError) as exc:
    print(" ".join(str(exc).split()))' "$scenario")"
[ -z "$problem" ] || user_error "$problem"
# a domain of its own unless the caller chose one; DDS stays on this machine (setup.bash)
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 60 + RANDOM % 40 ))}"
out_root="$repo/out/live"
summaries=()
for mode in "${modes[@]}"; do
  out="$out_root/$(basename "$scenario" .yaml)-$mode"
  rm -rf "$out"
  echo "=== $scenario, $mode drive mode: live graph in lockstep (ROS_DOMAIN_ID=$ROS_DOMAIN_ID)"
  # mwm-graph checks the scenario file before it starts a node or creates a folder
  mwm-graph --scenario "$scenario" --drive-mode "$mode" --record "$out/bag" \
    --summary-file "$out/driver_summary.json" --log-dir "$out/logs" --analyze
  summaries+=("$out/driver_summary.json")
done
[ ${#modes[@]} -lt 2 ] || mwm-plot overlay "${summaries[@]%/*}" --out "$out_root"  # overlay figure
echo "=== summary (scenario driver's view; thesis numbers where the thesis has them)"
python -m mwm_cycles.cycles.explain "${summaries[@]}"
echo "results and plots: $out_root"
