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

# `bench_run NAME OUT DEFAULT_SEEDS`: bench/NAME.py on the built runner, writing runs under
# bench/out/OUT and its section of bench/RESULTS.md, with the environment's settings.
bench_run() {
  /usr/bin/python3 "$ROOT/bench/$1.py" \
    --binary "$WS/devel/lib/fuzzy_slam/fuzzy_slam_offline" \
    --data "$DATA" --out "$ROOT/bench/out/$2" --results "$ROOT/bench/RESULTS.md" \
    --seeds "${SEEDS:-$3}" --jobs "${BENCH_JOBS:-1}" \
    --command "$(bench_command "$1.sh")" --cases "${CASES:-}" \
    ${SECTION:+--section "$SECTION"}
}
