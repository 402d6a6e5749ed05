#!/usr/bin/env bash
# Soak: 10^6 distributed lockstep steps of configs/examples/puma560-ctc.toml (1000 s at
# 1 kHz, trace decimated to every 1000th step), with the resident set size of
# every process (and its peak, VmHWM) sampled after 5 s and after 90 % of the steps.
# Usage: scripts/soak.sh [STEPS]   (needs a release build: cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-1000000}
cosim=target/release/cosim
run=soak-$$
out=$(mktemp -d)
duration=$(python3 -c "print($steps/1000)")
$cosim run configs/examples/puma560-ctc.toml --name "$run" --out "$out/run" --set run.duration="$duration" --set recording.every=1000 > "$out/log" 2>&1 &
sup=$!
rss() { for p in $sup $(pgrep -f -- "--run $run" || true); do [ -r /proc/$p/status ] || continue; echo "$(tr '\0' ' ' < /proc/$p/cmdline | awk '{print $2, $3}') pid $p VmRSS $(awk '/VmRSS/ {print $2, $3}' /proc/$p/status) peak (VmHWM) $(awk '/VmHWM/ {print $2, $3}' /proc/$p/status)"; done; }
sleep 5
echo "== after 5 s"; rss
while kill -0 $sup 2>/dev/null; do
  step=$($cosim ps --json 2>/dev/null | python3 -c "
import json,sys
try: r=[x for x in json.load(sys.stdin) if x['run']=='$run']
except Exception: r=[]
print(r[0]['step'] if r and r[0]['step'] is not None else 0)")
  if [ "$step" -ge $((steps * 9 / 10)) ]; then echo "== at step $step"; rss; break; fi
  sleep 0.1
done
wait $sup || true
tail -12 "$out/log"
python3 -c "import json; s=json.load(open('$out/run/summary.json')); print('status', s['status'], 'steps', s['steps'], 'loop wall', round(s['loop_wall_s'],1), 's')"
