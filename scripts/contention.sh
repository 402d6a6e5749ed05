#!/usr/bin/env bash
# Contention: the share of its core a pinned CPU loop in another session
# (setsid) keeps while a distributed graph runs on that core.
# Prints the loop's CPU time / wall time over a fixed window, first on the
# same core without the graph (the machine's own baseline), then with it.
# Usage: scripts/contention.sh [SECONDS]  (needs a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-5}
cosim=${COSIM:-target/release/cosim}
tmp=target/tmp/contention-$$
mkdir -p "$tmp"
trap 'kill -INT $sup 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$tmp"' EXIT
# A CPU loop for $secs wall seconds; prints its CPU share of that window.
loop='
import time, sys
w0 = time.monotonic(); c0 = time.process_time(); s = 0
while time.monotonic() - w0 < float(sys.argv[1]):
    for i in range(20000): s += i
print("%.3f" % ((time.process_time() - c0) / (time.monotonic() - w0)))
'
share() { setsid -w taskset -c "$1" python3 -c "$loop" "$secs"; }
$cosim run configs/examples/planar2-ctc.toml --set run.duration=5000 --set recording.every=100 ${SETS:-} \
  --name "contention-$$" --out "$tmp/run" ${RUN_ARGS:-} > "$tmp/log" 2>&1 &
sup=$!
# The graph's core once it has started (the supervisor pins itself first).
core=""
for _ in $(seq 100); do
  if $cosim ps 2>/dev/null | grep -q "contention-$$"; then
    core=$(taskset -cp $sup | awk -F': ' '{print $2}'); break
  fi
  sleep 0.1
done
[ -n "$core" ] || { echo "the graph did not start"; cat "$tmp/log"; exit 1; }
case $core in *[,-]*) core=${CORE:-1}; echo "graph not pinned ($(taskset -cp $sup)), loop on core $core";; esac
with=$(share "$core")
kill -0 $sup 2>/dev/null || { echo "the graph ended before the loop did"; cat "$tmp/log"; exit 1; }
kill -INT $sup; wait $sup || true
without=$(share "$core")
echo "core $core: loop share with the graph $with, without it $without"

