#!/usr/bin/env bash
# Registration against a map built at the reference poses, one command:
#   bash bench/run_registration_check.sh
# builds (scripts/build.sh), runs fuzzy_registration_check on intel, MRPT's
# simul.rawlog and (when bench/run_accuracy.sh has made it) the simulated
# corridor loop, with the sub-cell refinement on and off, and writes the
# section "## Registration against a reference-built map" of bench/RESULTS.md.
# Unlike the SLAM runs this has no feedback: the error of one registration
# does not change the map, so small changes to registration show up here
# without the seed-to-seed chaos of a whole run.
# Env: FUZZY_SLAM_WS (workspace, default: scripts/workspace.sh), FUZZY_SLAM_DATASETS.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/workspace.sh"
WS="$FUZZY_SLAM_WS"
DATA="${FUZZY_SLAM_DATASETS:-$ROOT/../shared/datasets}"
MRPT=/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map
DERIVED="$ROOT/bench/out/accuracy/derived"
export PATH="/usr/bin:$PATH"
bash "$ROOT/scripts/build.sh" >/dev/null
BIN="$WS/devel/lib/fuzzy_slam/fuzzy_registration_check"

rows=()
run() {  # label, then fuzzy_registration_check arguments
  local label="$1"
  shift
  for refine in on off; do
    local extra=(--param registration/hit_refine_iterations=10)
    [ "$refine" = off ] && extra=(--param registration/hit_refine_iterations=0)
    local out
    out="$("$BIN" "$@" "${extra[@]}")"
    local rms bias n
    n="$(sed -n 's/^scans mapped \([0-9]*\), registered \([0-9]*\), failed \([0-9]*\)/\2 (\3 failed)/p' <<<"$out")"
    rms="$(sed -n 's/^rms error \(.*\) m, \(.*\) deg/\1 m, \2 deg/p' <<<"$out")"
    bias="$(sed -n 's/^mean error in the sensor frame (bias) x \(.*\) m, y \(.*\) m, theta \(.*\) deg/\1 m, \2 m, \3 deg/p' <<<"$out")"
    rows+=("| $label | $refine | $n | $rms | $bias |")
    echo "$label, refinement $refine: $rms; bias $bias"
  done
}

[ -f "$DATA/intel.gt.tum" ] && run "intel" --input "$DATA/intel.raw.log.gz" --reference "$DATA/intel.gt.tum"
[ -f "$MRPT/simul.rawlog" ] && run "MRPT simul.rawlog" --input "$MRPT/simul.rawlog" \
  --reference "$MRPT/simul.rawlog.GT.txt" --reference-frame base
[ -f "$DERIVED/sim_loop.log.gz" ] && run "simulated corridor loop" --input "$DERIVED/sim_loop.log.gz" \
  --reference "$DERIVED/sim_loop.gt.tum" --sensor urg04lx

# How well each reference agrees with its own scans: every scan registered
# against its 5 neighbours either side (itself left out), by our fuzzy
# registration and by MRPT's ICP; where both deviate from the reference alike,
# the deviation is the reference's (bench/compare_deviations.py).
consistency=()
check() {  # label, reference, then fuzzy_registration_check arguments
  local label="$1" ref="$2"
  shift 2
  local out="$ROOT/bench/out/registration_check" name map
  mkdir -p "$out"
  name="$(tr -c 'A-Za-z0-9\n' _ <<<"$label")"
  # Against the 5 neighbours either side, then against the other passes (the
  # scans more than 30 away and within 5 m; every 5th scan, as each has its own map).
  for map in "--every 1 --neighbours 5" "--every 5 --other-passes 30"; do
    for method in fuzzy icp; do
      # shellcheck disable=SC2086
      "$BIN" "$@" --reference "$ref" $map --perturb 0.03,0.5 --method "$method" \
        --poses "$out/$name.${map##* }.$method.tum" >/dev/null
    done
    local py=(/usr/bin/python3 "$ROOT/bench/compare_deviations.py" "$ref"
      "$out/$name.${map##* }.fuzzy.tum" "$out/$name.${map##* }.icp.tum")
    local what="neighbours"
    [[ "$map" == *other-passes* ]] && what="other passes"
    echo "$label, $what: $("${py[@]}")"
    consistency+=("$("${py[@]}" --markdown "$label | $what")")
  done
}
[ -f "$DATA/intel.gt.tum" ] && check "intel" "$DATA/intel.gt.tum" --input "$DATA/intel.raw.log.gz"
[ -f "$MRPT/simul.rawlog" ] && check "MRPT simul.rawlog" "$MRPT/simul.rawlog.GT.txt" \
  --input "$MRPT/simul.rawlog" --reference-frame base
[ -f "$DERIVED/sim_loop.log.gz" ] && check "simulated corridor loop" "$DERIVED/sim_loop.gt.tum" \
  --input "$DERIVED/sim_loop.log.gz" --sensor urg04lx

SECTION="## Registration against a reference-built map (bench/run_registration_check.sh)"
{
  echo "$SECTION"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores. Date: $(date -u '+%Y-%m-%d %H:%M UTC'). Code: $(git -C "$ROOT" rev-parse --short HEAD)."
  echo "Command: \`bash bench/run_registration_check.sh\`. The map holds every scan at its reference pose;"
  echo "every 5th scan is registered from its reference pose moved by up to +-0.08 m and +-1.7 deg (uniform,"
  echo "seed 1). Error = reference -> registered pose, in the sensor frame; bias = its mean."
  echo
  echo "| log | sub-cell refinement | scans registered | rms error | bias x, y, theta |"
  echo "|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
  echo
  echo "How well the reference agrees with its own scans: every scan registered, from its reference"
  echo "pose moved by up to +-0.03 m and +-0.5 deg, against other scans at their reference poses (itself"
  echo "left out): its neighbours (the 5 either side), or the other passes (the scans more than 30"
  echo "away in the log and within 5 m, every 5th scan: where the robot came back). Both by our fuzzy registration and"
  echo "by MRPT's ICP (mrpt::slam::CICP, point to point); deviation = registered - reference pose."
  echo "Against an exact reference the deviations are each method's own error, which hardly correlate"
  echo "between the two (the simulated logs, the control). Where they do correlate, the reference is"
  echo "off: the common part, the square root of their covariance (\`bench/compare_deviations.py\`),"
  echo "estimates its error, per scan against the neighbours, between passes against the other passes."
  echo
  echo "| log | map | scans | fuzzy: rms deviation | ICP: rms deviation | correlation x, y, theta | common part |"
  echo "|---|---|---|---|---|---|---|"
  printf '%s\n' "${consistency[@]}"
} >"$ROOT/bench/out/registration_check.md"
/usr/bin/python3 - "$ROOT/bench/RESULTS.md" "$ROOT/bench/out/registration_check.md" "$SECTION" <<'EOF'
import sys
results, section_file, title = sys.argv[1:4]
new = open(section_file).read().rstrip('\n') + '\n'
text = open(results).read()
start = text.find(title)
if start < 0:
    text = text.rstrip('\n') + '\n\n' + new
else:
    end = text.find('\n## ', start + len(title))
    text = text[:start] + new + ('\n' + text[end + 1:] if end >= 0 else '')
open(results, 'w').write(text)
EOF
echo "wrote the section to bench/RESULTS.md"
