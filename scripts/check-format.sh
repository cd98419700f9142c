#!/usr/bin/env bash
# Exits 1, naming the files, when a C++ source of the tree differs from what clang-format
# (.clang-format) lays out; `clang-format -i FILE` fixes one. A test runs it (Format.*).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then
  echo "check-format.sh: clang-format is not installed (scripts/setup.sh installs it)" >&2
  exit 1
fi
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
else
  mapfile -t files < <(find src render tests bench python -name '*.cpp' -o -name '*.hpp' | sort)
fi
drifted=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || drifted+=("$f")
done
if [ ${#drifted[@]} -gt 0 ]; then
  echo "check-format.sh: ${#drifted[@]} file(s) differ from .clang-format's layout (clang-format -i FILE):" >&2
  printf '  %s\n' "${drifted[@]}" >&2
  exit 1
fi
echo "check-format.sh: ${#files[@]} files follow .clang-format"
