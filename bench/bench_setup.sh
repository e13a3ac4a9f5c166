# Sourced by the bench/run_*.sh runners: the checkout (ROOT), the workspace (WS, built here),
# the datasets (DATA), Debian's python first on PATH, and `bench_command SCRIPT`: the command
# as the results file shows it, with the settings that change what it runs.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/workspace.sh"
WS="$FUZZY_SLAM_WS"
DATA="${FUZZY_SLAM_DATASETS:-$ROOT/../shared/datasets}"
export PATH="/usr/bin:$PATH"

bash "$ROOT/scripts/build.sh" >/dev/null

bench_command() {
  local cmd="bash bench/$1" v
  for v in BENCH_JOBS SECTION CASES SEEDS; do
    if [ -n "${!v:-}" ]; then cmd="$v=\"${!v}\" $cmd"; fi
  done
  echo "$cmd"
}
