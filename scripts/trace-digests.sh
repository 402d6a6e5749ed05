#!/usr/bin/env bash
# Prints the SHA-256 of trace.csv for every scenario under configs/, run
# in-process (and, with --distributed, over the process graph too), so that
# a refactor can be checked to leave every trace byte-identical:
#   scripts/trace-digests.sh > before.txt; (change); scripts/trace-digests.sh > after.txt; diff before.txt after.txt
set -euo pipefail
cd "$(dirname "$0")/.."
cosim=${COSIM:-target/release/cosim}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
engines=(--in-process)
[ "${1:-}" = "--distributed" ] && engines+=("")
for f in $(find configs -name '*.toml' | sort); do
  for e in "${engines[@]}"; do
    out="$tmp/run"
    "$cosim" run "$f" $e --out "$out" --force --name digest >/dev/null 2>&1 || true
    if [ -f "$out/trace.csv" ]; then
      echo "$(sha256sum < "$out/trace.csv" | cut -c1-16) ${e:-distributed} $f"
    else
      echo "no-trace ${e:-distributed} $f"
    fi
    rm -rf "$out"
  done
done
