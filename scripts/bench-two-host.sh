#!/usr/bin/env bash
# The two-host rows of `cosim bench` across two network namespaces joined by
# a veth pair, as tests/crosshost.rs builds them: host A (supervisor, plant,
# the bench) in one, host B (`cosim bench --peer`: observer, controller and
# the ping answerer) in the other, each with its own /dev/shm and iceoryx2
# root, so nothing passes through shared memory. Needs root (ip netns).
#   scripts/bench-two-host.sh [--steps 3000 --reps 3 ...]   (bench arguments)
# The link is mutual TLS over QUIC (keys from `cosim keys` for the two
# namespaces) and then plain TCP (--insecure), one after the other
# (TRANSPORTS="tls insecure" by default); the bench's two-host rows of each
# are printed, and the TLS / TCP ratio of the split step and of the round
# trip.
# With RUN=1 it also times the 20 s default scenario split the same way
# (`cosim run` on A, `cosim node` on B) and prints its wall time and network
# percentiles, once per split of SPLITS (space-separated; each a comma list
# of the nodes on B; default "observer,controller"), e.g.
#   RUN=1 BENCH=0 SPLITS="observer,controller controller observer" scripts/bench-two-host.sh
# (BENCH=0 skips the bench rows; RUN_TRANSPORT=insecure times the run over
# plain TCP instead of TLS.) With STEPS=N the run is N steps long (its trace
# every 1000th step) and host A's supervisor's resident set size is printed
# at 10 % and at 90 % of the steps (rows of network.csv); SCENARIO=FILE runs
# that scenario (1 ms period) instead of the embedded default, e.g. the soak
#   RUN=1 BENCH=0 STEPS=1000000 SCENARIO=configs/examples/puma560-ctc.toml scripts/bench-two-host.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cosim=$(realpath "${COSIM:-target/release/cosim}")
tag=$$
a=cbha$tag b=cbhb$tag va=vbha$tag vb=vbhb$tag
net=10.252.$((tag % 250 + 1))
tmp=$(mktemp -d)
cleanup() { ip netns del "$a" 2>/dev/null || true; ip netns del "$b" 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
ip netns add "$a"
ip netns add "$b"
ip link add "$va" type veth peer name "$vb"
ip link set "$va" netns "$a"
ip link set "$vb" netns "$b"
ip -n "$a" addr add "$net.1/30" dev "$va"
ip -n "$b" addr add "$net.2/30" dev "$vb"
for n in "$a" "$b"; do ip -n "$n" link set lo up; done
ip -n "$a" link set "$va" up
ip -n "$b" link set "$vb" up
mkdir -m 700 "$tmp/iox2-a" "$tmp/iox2-b"
"$cosim" keys "$tmp/keys" --graph bench-two-host --host "a=$net.1" --host b >/dev/null
# The endpoint and each host's flags of transport $1.
link() {
  case $1 in
    tls) ep=quic/$net.1:7447 flags_a="--tls-dir $tmp/keys/a" flags_b="--tls-dir $tmp/keys/b" ;;
    insecure) ep=tcp/$net.1:7447 flags_a=--insecure flags_b=--insecure ;;
    *) echo "scripts/bench-two-host.sh: unknown transport $1 (tls, insecure)" >&2; exit 2 ;;
  esac
}
# On host $1: $2… in its namespace with a private /dev/shm and its own root.
on() {
  local ns=$1 root=$2
  shift 2
  ip netns exec "$ns" env COSIM_IOX2_ROOT="$root" sh -c 'mount -t tmpfs tmpfs /dev/shm && exec "$@"' sh "$@"
}
if [ "${BENCH:-1}" != 0 ]; then
  for t in ${TRANSPORTS:-tls insecure}; do
    link "$t"
    # shellcheck disable=SC2086
    on "$b" "$tmp/iox2-b" "$cosim" bench --peer "$ep" $flags_b --host B &
    peer=$!
    # shellcheck disable=SC2086
    on "$a" "$tmp/iox2-a" "$cosim" bench --two-host "$ep" $flags_a --remote-peer --json "$@" > "$tmp/bench-$t.json"
    wait "$peer"
  done
  python3 - "$tmp"/bench-*.json <<'PY'
import json, sys
got = {}
for f in sys.argv[1:]:
    r = json.load(open(f))
    t = r["two_host"][0]
    got[t["transport"]] = t
    print(f"{t['transport']:>8} at {t['endpoint']}: split step {t['split_us']:.1f} µs (A free {t['split_free_us']:.1f} µs), "
          f"plain round trip {t['round_trip_us']:.1f} µs, split / (2 × round trip) {t['ratio_split_to_two_round_trips']:.2f}, "
          f"trace == in-process: {t['traces_equal']}")
if "tls" in got and "insecure" in got:
    s, p = got["tls"], got["insecure"]
    print(f"TLS / TCP: split step {s['split_us'] / p['split_us']:.2f}, round trip {s['round_trip_us'] / p['round_trip_us']:.2f}")
PY
fi
if [ "${RUN:-0}" = 1 ]; then
  link "${RUN_TRANSPORT:-tls}"
  for split in ${SPLITS:-observer,controller}; do
    nodes="" place=""
    for r in ${split//,/ }; do
      nodes="$nodes \"$cosim\" node $r --connect $ep $flags_b --host B &"
      place="$place --place $r=remote"
    done
    on "$b" "$tmp/iox2-b" sh -c "$nodes wait" &
    b_pid=$!
    long=()
    [ -n "${STEPS:-}" ] && long=(--set "run.duration=$(python3 -c "print(($STEPS - 1) / 1000)")" --set recording.every=1000)
    # shellcheck disable=SC2086
    on "$a" "$tmp/iox2-a" "$cosim" run ${SCENARIO:-} $place --listen "$ep" $flags_a --out "$tmp/run" --force "${long[@]}" >/dev/null &
    a_pid=$!
    if [ -n "${STEPS:-}" ]; then
      # The supervisor's VmRSS when network.csv holds 10 % and 90 % of the steps.
      for at in $((STEPS / 10)) $((STEPS * 9 / 10)); do
        while kill -0 "$a_pid" 2>/dev/null; do
          rows=$(($(wc -l 2>/dev/null < "$tmp/run/network.csv" || echo 1) - 1))
          sup=$(pgrep -o -f -- "--out $tmp/run --force" || true)
          if [ "$rows" -ge "$at" ] && [ -n "$sup" ]; then
            echo "supervisor at step $rows: VmRSS $(awk '/VmRSS/ {print $2, $3}' "/proc/$sup/status")"
            break
          fi
          sleep 0.2
        done
      done
    fi
    wait "$a_pid"
    wait "$b_pid"
    python3 - "$tmp/run/summary.json" "$split" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
n = s["network"]
print(f"on host B: {sys.argv[2]}: {s['steps']} steps, wall {s['wall_time_s']:.2f} s, round trip p50 {n['round_trip']['p50_us']:.1f} µs p99 {n['round_trip']['p99_us']:.1f} µs, host B p50 {n['remote']['p50_us']:.1f} µs, network p50 {n['network']['p50_us']:.1f} µs")
PY
  done
fi
