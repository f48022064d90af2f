#!/usr/bin/env bash
# two_host_test.sh BIN_DIR PMD: procman across two hosts. Two network namespaces, "robot"
# and "base", are joined by a link that a third one ("wire") forwards frames over
# (procman-lossy-link, which drops a share of them where the kernel lacks tc netem, as this
# one does; with sch_netem, netem does the dropping); LCM runs multicast with ttl=1 over
# it. A deputy runs in each host; sheriffs run on base. Checked: the sheriff starts groups
# on both hosts; a killed command is respawned; the link goes down for 3 s and comes back
# and the states reconverge without duplicate processes; with 20 % of frames dropped,
# commands still start and stop. Prints the measured figures.
# Everything happens inside a private mount + network namespace: no real interface is touched.
set -euo pipefail
if [[ "${PMTWO_INSIDE:-}" != 1 ]]; then
  exec unshare --mount --net -- env PMTWO_INSIDE=1 bash "$0" "$@"
fi
BIN=$1
PMD=$2
mount --make-rprivate /
mkdir -p /run/netns
mount -t tmpfs tmpfs /run/netns
WORK=$(mktemp -d /tmp/procman-two-host.XXXXXX)
PIDS=()
LINK_PID=

fail() {
  echo "FAIL: $*" >&2
  for f in "$WORK"/*.log; do echo "--- $f" >&2; tail -n 25 "$f" >&2; done
  exit 1
}

# Live processes whose command line contains $1 (the commands' markers), one pid a line.
# Zombies have an empty cmdline, so they never match. The last character goes in brackets
# so that grep's own command line does not match its pattern.
marked() {
  local pattern="${1%?}[${1: -1}]"
  grep -lsa -- "$pattern" /proc/[0-9]*/cmdline | cut -d/ -f3 || true
}
count() { marked "$1" | wc -l; }
now_ms() { date +%s%3N; }

cleanup() {
  set +e
  [[ -n $LINK_PID ]] && kill "$LINK_PID" 2>/dev/null
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  for p in $(marked pmtwo-); do kill -KILL "$p" 2>/dev/null; done
  rm -rf "$WORK"
}
trap cleanup EXIT

ip netns add robot
ip netns add base
ip netns add wire
ip link add r0 netns robot type veth peer name wr netns wire
ip link add b0 netns base type veth peer name wb netns wire
addr=1
for host in robot base; do
  dev=${host:0:1}0
  ip -n $host link set lo up
  ip -n $host addr add 10.254.0.$addr/24 dev $dev
  ip -n $host link set $dev up multicast on
  ip -n $host route add 224.0.0.0/4 dev $dev
  addr=$((addr + 1))
done
ip -n wire link set wr up
ip -n wire link set wb up

start_link() {  # $1: loss
  [[ -n $LINK_PID ]] && { kill "$LINK_PID"; wait "$LINK_PID" 2>/dev/null || true; }
  ip netns exec wire "$BIN/procman-lossy-link" wr wb "$1" 7 >> "$WORK/link.log" 2>&1 &
  LINK_PID=$!
  sleep 0.1
}
start_link 0

export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=1"
export FOOTHOLD_BIN=$BIN
ip netns exec robot "$BIN/procman-deputy" -n robot -v > "$WORK/robot.log" 2>&1 &
PIDS+=($!)
ROBOT_DEPUTY=$!
ip netns exec base "$BIN/procman-deputy" -n base -v > "$WORK/base.log" 2>&1 &
PIDS+=($!)
BASE_DEPUTY=$!
sleep 1.7  # discovery

# 0. A second deputy named "robot" (here on base) hears the first answer and exits at once.
t0=$(now_ms)
if ip netns exec base "$BIN/procman-deputy" -n robot > "$WORK/duplicate.log" 2>&1; then
  fail "a second deputy named robot kept running"
fi
grep -q 'another deputy named "robot"' "$WORK/duplicate.log" || fail "the duplicate deputy did not say why it exited"
echo "duplicate deputy refused after $(( $(now_ms) - t0 )) ms"

# sheriff SCRIPT LOG: one sheriff on base running SCRIPT to its end.
sheriff() {
  ip netns exec base "$BIN/procman-sheriff" --no-gui --script "$1" --on-script-complete exit \
    --script-timeout "${TIMEOUT:-20}" "$PMD" >> "$WORK/$2.log" 2>&1
}

# 1. The sheriff on base starts the groups of both hosts.
t0=$(now_ms)
sheriff start-all sheriff || fail "start-all did not complete"
echo "start-all on both hosts: $(( $(now_ms) - t0 )) ms (sheriff start, deputy discovery answer, orders, reports)"
declare -A baseline
for m in bridge lidar stereo seg planner; do
  baseline[$m]=$(count "pmtwo-$m")
  [[ ${baseline[$m]} -ge 1 ]] || fail "$m is not running"
done
[[ ${baseline[stereo]} -eq 3 ]] || fail "stereo should be 3 processes, is ${baseline[stereo]}"
latency() {  # $1: title. Order-to-start latencies the deputies logged so far.
  grep -h "after the sheriff sent the order" "$WORK/robot.log" "$WORK/base.log" |
    sed -E 's/.*, ([0-9.]+) ms after.*/\1/' | sort -n > "$WORK/latency.txt"
  local n
  n=$(wc -l < "$WORK/latency.txt")
  echo "$1 order-to-start latency, sheriff's publish to the deputy's fork (ms): min $(head -1 "$WORK/latency.txt")" \
    "median $(sed -n "$(( (n + 1) / 2 ))p" "$WORK/latency.txt") max $(tail -1 "$WORK/latency.txt") (n=$n)"
}
latency "first start:"

# 2. A killed command is respawned by its deputy.
old=$(marked pmtwo-bridge)
t0=$(now_ms)
kill -KILL "$old"
new=
for _ in $(seq 1 400); do
  new=$(marked pmtwo-bridge)
  [[ -n $new && $new != "$old" ]] && break
  sleep 0.005
done
[[ -n $new && $new != "$old" ]] || fail "bridge was not respawned"
echo "respawn after SIGKILL: $(( $(now_ms) - t0 )) ms until this script saw the new process (its /proc polling included)"
sleep 0.1
exit_ms=$(grep "\"bridge\" pid $old exited" "$WORK/robot.log" | sed -E 's/^[^T]*T([0-9:.]+)Z.*/\1/')
spawn_ms=$(grep "respawned \"bridge\" pid $new" "$WORK/robot.log" | sed -E 's/^[^T]*T([0-9:.]+)Z.*/\1/')
echo "respawn in the deputy, reaped to forked: $(awk -v a="$exit_ms" -v b="$spawn_ms" 'BEGIN {
  split(a, x, ":"); split(b, y, ":"); printf "%.0f", ((y[1] - x[1]) * 3600 + (y[2] - x[2]) * 60 + y[3] - x[3]) * 1000 }') ms (back-off 10 ms)"
sheriff check sheriff || fail "not everything running after the respawn"

# 2b. The interactive sheriff: restart a command and watch its output (PMD_PRINTF).
(sleep 0.5; echo "output planner"; sleep 0.3; echo "restart planner"; sleep 1.2; echo quit) |
  ip netns exec base "$BIN/procman-sheriff" "$PMD" > "$WORK/interactive.out" 2>> "$WORK/interactive.log" ||
  fail "the interactive sheriff failed"
grep -q "hello from the planner" "$WORK/interactive.out" || fail "no output of planner through PMD_PRINTF"
grep -q "output of planner" "$WORK/interactive.out" || fail "no output view"
echo "interactive sheriff: restart + output through PMD_PRINTF ok"

# 3. The link goes down for 3 s. Meanwhile a sheriff asks for the robot group's restart and
# bridge is killed again (its deputy respawns it alone). Back up: everything reconverges.
robot_before=$(marked pmtwo-lidar)
ip -n wire link set wr down
t_down=$(now_ms)
TIMEOUT=30 sheriff restart-robot outage &
OUTAGE=$!
sleep 0.5
kill -KILL "$(marked pmtwo-bridge)"
sleep 2.5
ip -n wire link set wr up
t_up=$(now_ms)
wait $OUTAGE || fail "restart-robot did not complete after the link came back"
echo "link down $(( t_up - t_down )) ms; restart ordered during the outage completed $(( $(now_ms) - t_up )) ms after the link came back"
[[ $(marked pmtwo-lidar) != "$robot_before" ]] || fail "lidar was not restarted"
sheriff check sheriff || fail "states did not reconverge"
for m in bridge lidar stereo seg planner; do
  [[ $(count "pmtwo-$m") -eq ${baseline[$m]} ]] || fail "$m has $(count "pmtwo-$m") processes, expected ${baseline[$m]}"
done
echo "after the outage: one instance of every command, no duplicates"

# 4. 20 % of frames lost in both directions: stop and start still complete. tc netem does
# the dropping where the kernel has it; otherwise the forwarder does.
if ip netns exec wire tc qdisc add dev wr root netem loss 20% 2>/dev/null &&
   ip netns exec wire tc qdisc add dev wb root netem loss 20% 2>/dev/null; then
  echo "loss by tc netem"
else
  ip netns exec wire tc qdisc del dev wr root 2>/dev/null || true
  echo "loss by procman-lossy-link (this kernel has no sch_netem)"
  start_link 0.2
fi
for cycle in 1 2 3; do
  t0=$(now_ms)
  TIMEOUT=30 sheriff stop-all lossy || fail "stop-all under 20 % loss (cycle $cycle)"
  t_stop=$(( $(now_ms) - t0 ))
  [[ -z $(marked pmtwo-) ]] || fail "processes left after stop-all under loss: $(marked pmtwo-)"
  t0=$(now_ms)
  TIMEOUT=30 sheriff start-all lossy || fail "start-all under 20 % loss (cycle $cycle)"
  echo "20 % loss, cycle $cycle: stop-all ${t_stop} ms, start-all $(( $(now_ms) - t0 )) ms"
done
for m in bridge lidar stereo seg planner; do
  [[ $(count "pmtwo-$m") -eq ${baseline[$m]} ]] || fail "$m has $(count "pmtwo-$m") processes after the lossy cycles"
done
start_link 0
ip netns exec wire tc qdisc del dev wr root 2>/dev/null || true
ip netns exec wire tc qdisc del dev wb root 2>/dev/null || true
tail -n 1 "$WORK/link.log"

latency "all starts, lossless and lossy:"

# 5. Deputies stop their commands on SIGTERM.
kill -TERM "$ROBOT_DEPUTY" "$BASE_DEPUTY"
wait "$ROBOT_DEPUTY" || fail "robot deputy exited non-zero"
wait "$BASE_DEPUTY" || fail "base deputy exited non-zero"
PIDS=()
[[ -z $(marked pmtwo-) ]] || fail "processes left after the deputies exited: $(marked pmtwo-)"
echo "PASS"
