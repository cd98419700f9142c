#!/usr/bin/env bash
# Builds and runs the queue's hold model (hold.cpp): bench/hold/hold.sh N [EVENTS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(git -C "$here" rev-parse --show-toplevel)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
g++ -std=c++20 -O3 -DNDEBUG -I"$root/src" -I/usr/include/eigen3 "$here/hold.cpp" -o "$out/hold"
"$out/hold" "$@"
