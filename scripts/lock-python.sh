#!/usr/bin/env bash
# Regenerates tests/python/requirements.lock: the newest wheels of the tests'
# Python packages for this machine's CPython (x86_64 Linux), pinned with hashes.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/pip" download -q -d "$tmp/wheels" --only-binary=:all: \
  iceoryx2==0.10.0 flatbuffers mcap zstandard "maturin>=1.7,<2" numpy
# FMPy (tests/fmu.rs) without the dependencies its simulation does not
# import (cmake, Jinja2, lark, msgpack, nbformat and theirs).
"$tmp/venv/bin/pip" download -q -d "$tmp/wheels" --only-binary=:all: --no-deps fmpy==0.3.32 lxml attrs
# Zenoh's own Python binding (tests/crosshost.rs: the hostile peer,
# tests/python/hostile_peer.py).
"$tmp/venv/bin/pip" download -q -d "$tmp/wheels" --only-binary=:all: --no-deps eclipse-zenoh==1.10.2
{
  echo "# The Python packages of the tests, pinned with hashes (pip install --require-hashes)."
  echo "# scripts/test installs them into target/pyenv; regenerate with scripts/lock-python.sh."
  for f in "$tmp"/wheels/*.whl; do
    b=$(basename "$f")
    echo "$(echo "$b" | cut -d- -f1)==$(echo "$b" | cut -d- -f2) --hash=sha256:$(sha256sum "$f" | cut -d' ' -f1)"
  done
} > tests/python/requirements.lock
