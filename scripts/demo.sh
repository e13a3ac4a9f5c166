#!/usr/bin/env bash
# The README's main command (`make demo`): on a fresh machine it installs the Debian
# packages, builds, starts a private roscore, the simulated robot with its virtual
# URG-04LX (scripts/sim_ros_node.py) and the fuzzy_slam nodelet in driver mode
# (launch/urg04lx.launch: MRPT's real CHokuyoURG driver talking to the emulated device),
# drives the route round the corridor loop, saves the map and the trajectory, prints
# ATE/RPE against the ground truth (bench/score.py) and the time per scan, and exits.
#
# Environment (or make variables: `make demo rviz=true speedup=2`):
#   RVIZ=auto|true|false   open rviz with rviz/fuzzy_slam.rviz (auto: when $DISPLAY is set)
#   SPEEDUP=1              simulated seconds per wall second (route: ~115 s simulated)
#   LINK=tcp|pty           how the driver reaches the device: TCP on loopback, or a
#                          pseudo-terminal standing in for /dev/ttyACM0
#   SOURCE=sim|log         what the device measures: the simulated corridor loop (with
#                          odometry and ground truth), or the recorded URG-04LX log
#                          (../shared/datasets/urg04lx-mines-exp2.dat.gz or DEMO_LOG; no
#                          odometry, no truth: the map is the result)
#   DEMO_OUT=.build/demo   where the map, trajectories, logs and summary go
#   SKIP_INSTALL=1 SKIP_BUILD=1   skip those steps (already done)
#   SEED=1                 noise seed of the simulation
#   DEMO_MASTER_PORT       port of the demo's own roscore (default: a free one)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RVIZ="${RVIZ:-auto}"
SPEEDUP="${SPEEDUP:-1}"
LINK="${LINK:-tcp}"
SOURCE="${SOURCE:-sim}"
SEED="${SEED:-1}"
OUT="${DEMO_OUT:-$ROOT/.build/demo}"
export PATH="/usr/bin:$PATH"

if [ "$RVIZ" = auto ]; then
  if [ -n "${DISPLAY:-}" ]; then RVIZ=true; else RVIZ=false; fi
fi
case "$LINK" in tcp|pty) ;; *) echo "demo: LINK must be tcp or pty, not '$LINK'" >&2; exit 2;; esac
case "$SOURCE" in sim|log) ;; *) echo "demo: SOURCE must be sim or log, not '$SOURCE'" >&2; exit 2;; esac
DATASETS="${FUZZY_SLAM_DATASETS:-$ROOT/../shared/datasets}"
LOG="${DEMO_LOG:-$DATASETS/urg04lx-mines-exp2.dat.gz}"
if [ "$SOURCE" = log ] && [ ! -f "$LOG" ]; then
  echo "demo: SOURCE=log needs the recorded URG log, not found at $LOG (set DEMO_LOG)" >&2
  exit 2
fi

step() { echo; echo "=== demo: $*"; }

if [ "${SKIP_INSTALL:-0}" != 1 ]; then
  step "installing Debian packages (scripts/install_deps.sh)"
  bash "$ROOT/scripts/install_deps.sh"
fi
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  step "building (scripts/build.sh)"
  bash "$ROOT/scripts/build.sh"
fi
set +u  # ROS's setup scripts read unset variables
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
set -u

mkdir -p "$OUT"
rm -f "$OUT"/truth.tum "$OUT"/odometry.tum "$OUT"/trajectory.tum "$OUT"/map*
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# A private ROS master, so the demo never mixes with another roscore on this machine.
MASTER_PORT="${DEMO_MASTER_PORT:-$(free_port)}"
export ROS_MASTER_URI="http://127.0.0.1:$MASTER_PORT"
export ROS_IP=127.0.0.1
export ROS_LOG_DIR="$OUT/ros_log"

PIDS=()
cleanup() {
  local pid
  for ((i=${#PIDS[@]}-1; i>=0; i--)); do
    pid="${PIDS[$i]}"
    kill -INT "$pid" 2>/dev/null || true
  done
  # INT, then TERM, then KILL, each given 5 s: a process that ignores the
  # first two must not keep the demo from ending.
  for pid in "${PIDS[@]}"; do
    for sig in TERM KILL; do
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null || break
      echo "demo: process $pid still running, sending SIG$sig" >&2
      kill "-$sig" "$pid" 2>/dev/null || true
    done
    wait "$pid" 2>/dev/null || true
  done
}
trap cleanup EXIT

step "roscore on $ROS_MASTER_URI (logs in $OUT)"
roscore -p "$MASTER_PORT" > "$OUT/roscore.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do rosparam get /run_id > /dev/null 2>&1 && break; sleep 0.2; done
rosparam get /run_id > /dev/null 2>&1 || { echo "demo: roscore did not come up" >&2; exit 1; }

if [ "$LINK" = tcp ]; then
  EMU_PORT="$(free_port)"
  SIM_LINK=(_tcp_port:="$EMU_PORT")
  DRIVER_ARGS=(ip_address:=127.0.0.1 ip_port:="$EMU_PORT")
  WHERE="TCP 127.0.0.1:$EMU_PORT"
else
  SIM_LINK=(_tcp_port:=-1 _pty_link:="$OUT/ttyACM0")
  DRIVER_ARGS=(port:="$OUT/ttyACM0")
  WHERE="pty $OUT/ttyACM0"
fi

wait_for_line() {  # FILE TEXT: until TEXT appears in FILE (bounded)
  for _ in $(seq 200); do grep -q "$2" "$1" && return 0; sleep 0.1; done
  cat "$1" >&2
  return 1
}

if [ "$SOURCE" = sim ]; then
  step "simulated robot + virtual URG-04LX on $WHERE (speedup $SPEEDUP)"
  python3 "$ROOT/scripts/sim_ros_node.py" "${SIM_LINK[@]}" _speedup:="$SPEEDUP" \
    _seed:="$SEED" _truth_tum:="$OUT/truth.tum" _odom_tum:="$OUT/odometry.tum" \
    > "$OUT/sim.log" 2>&1 &
  PIDS+=($!)
  SIM_PID=$!
  wait_for_line "$OUT/sim.log" "virtual URG-04LX ready"
  SLAM_ARGS=(odom_frame:=odom motion_model:=odometry laser_pose_from_tf:=true)
  # The route takes ~115 simulated seconds; give up well after that.
  CLIENT_ARGS=(--timeout "$(python3 -c "print(int(200 / $SPEEDUP + 120))")")
else
  step "virtual URG-04LX replaying $LOG on $WHERE at $(python3 -c "print(10 * $SPEEDUP)") Hz"
  EMU_LINK=(--tcp "${EMU_PORT:-0}")
  [ "$LINK" = pty ] && EMU_LINK=(--pty "$OUT/ttyACM0")
  python3 "$ROOT/scripts/urg_emulator.py" "${EMU_LINK[@]}" --source log --log "$LOG" \
    --rate "$(python3 -c "print(10 * $SPEEDUP)")" --wait-for-host --exit-when-done \
    > "$OUT/sim.log" 2>&1 &
  PIDS+=($!)
  SIM_PID=$!
  wait_for_line "$OUT/sim.log" "READY"
  # The log has no odometry the nodelet could use: map -> base_link, constant velocity.
  SLAM_ARGS=(motion_model:=constant_velocity)  # launch defaults: no odom frame, laser at base
  CLIENT_ARGS=(--done-when-exits "$SIM_PID" --timeout "$(python3 -c "print(int(70 / $SPEEDUP + 120))")")
fi

step "fuzzy_slam nodelet in driver mode (launch/urg04lx.launch, rviz=$RVIZ)"
roslaunch fuzzy_slam urg04lx.launch "${DRIVER_ARGS[@]}" "${SLAM_ARGS[@]}" rviz:="$RVIZ" \
  > "$OUT/fuzzy_slam.log" 2>&1 &
PIDS+=($!)
SLAM_PID=$!

step "mapping; progress every 10 s"
WATCH=(--watch-pid "$SLAM_PID")
[ "$SOURCE" = sim ] && WATCH+=(--watch-pid "$SIM_PID")
if ! python3 "$ROOT/scripts/demo_client.py" --out "$OUT" "${CLIENT_ARGS[@]}" "${WATCH[@]}"; then
  echo "demo: see $OUT/fuzzy_slam.log and $OUT/sim.log" >&2
  exit 1
fi
if [ "$SOURCE" = log ]; then
  step "done: the recorded log has no ground truth; judge the map in $OUT (map.pgm, map_*.png)"
  exit 0
fi

step "accuracy against the ground truth (bench/score.py; laser poses)"
# Poses are matched by timestamp: a scan's stamp is when the nodelet got it from the
# driver, the truth's when the simulator measured the sweep (a few ms earlier, more on a
# busy machine); anything under half the scan period is the same sweep.
MAX_DT="$(python3 -c "print(round(0.45 * 0.1 / $SPEEDUP, 4))")"
echo "--- fuzzy_slam:"
python3 "$ROOT/bench/score.py" "$OUT/trajectory.tum" "$OUT/truth.tum" --max-dt "$MAX_DT" \
  | tee "$OUT/score.txt"
echo "--- wheel odometry alone (the baseline):"
python3 "$ROOT/bench/score.py" "$OUT/odometry.tum" "$OUT/truth.tum" --max-dt "$MAX_DT" \
  | tee "$OUT/score_odometry.txt"
step "done: map, trajectory and logs in $OUT"
