#!/usr/bin/env bash
# lcm-spy, with foothold's jar on the classpath, decodes a foothold channel published by a
# C++ service. Runs under Xvfb inside a network namespace (tests/CMakeLists.txt).
# usage: test_spy.sh PUBLISHER PROBE_CLASSES_DIR CLASSPATH SCREENSHOT
set -euo pipefail
publisher=$1 probe_dir=$2 classpath=$3 screenshot=$4
"$publisher" 40 &
publisher_pid=$!
trap 'kill $publisher_pid 2>/dev/null || true' EXIT
xvfb-run -a -s "-screen 0 1280x900x24" \
  java -Djava.net.preferIPv4Stack=true -cp "$probe_dir:$classpath" FootholdSpyProbe \
  TERRAIN_REGIONS planar_region_list_t "$screenshot" 30
test -s "$screenshot"
echo "screenshot: $screenshot"
