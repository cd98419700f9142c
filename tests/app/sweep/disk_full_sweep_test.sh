#!/usr/bin/env bash
# A disk that fills mid-sweep (docs/sweep.md, "Bad input"): the sweep's folder is a 3 MB tmpfs in a
# mount namespace of its own, too small for its four runs with checkpoints. The runs it fails say
# why (--status names "No space left on device"), nothing half-written is left (no temporary, every
# CSV, JSON and PNG complete), and once the tmpfs is grown `grainreel sweep --resume` finishes the
# sweep, its sweep.csv equal to the same sweep on a roomy disk.
#
# usage: disk_full_sweep_test.sh path/to/grainreel path/to/scene.toml
set -euo pipefail
grainreel=${1:?usage: $0 grainreel scene.toml}
scene=${2:?}

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# A tmpfs needs root, or a user namespace that maps this user to root.
if [ "$EUID" -eq 0 ]; then
  isolate=(unshare --mount)
elif unshare --user --map-root-user --mount true 2>/dev/null; then
  isolate=(unshare --user --map-root-user --mount)
else
  fail "needs root or unprivileged user namespaces to mount a small tmpfs (CI runs the tests as root)"
fi

tmp=$(mktemp -d /tmp/grainreel-disk-full.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/disk"
sweep_args=("$scene" --grid material.wall.friction=0.5,1,2,5 --set run.duration=0.02
            --set run.checkpoint_interval=0.005 --quiet --jobs 2)

"$grainreel" sweep "${sweep_args[@]}" -o "$tmp/roomy" || fail "the sweep on a roomy disk failed"

# Everything on the small disk happens inside the namespace; what it saw comes out in files.
"${isolate[@]}" bash -s "$grainreel" "$tmp" "${sweep_args[@]}" <<'INSIDE'
set -uo pipefail
grainreel=$1 tmp=$2
shift 2
fail() { echo "FAIL: $*" >&2; exit 1; }
mount -t tmpfs -o size=3m tmpfs "$tmp/disk" || fail "cannot mount a tmpfs"
"$grainreel" sweep "$@" -o "$tmp/disk/s" 2>"$tmp/full.err"
status=$?
[ "$status" -eq 1 ] || fail "the sweep on a full disk exited $status, not 1: $(cat "$tmp/full.err")"
"$grainreel" sweep --status "$tmp/disk/s" >"$tmp/status.txt" 2>&1
grep -q "No space left on device" "$tmp/status.txt" || fail "--status does not say the disk is full: $(cat "$tmp/status.txt")"
leftovers=$(find "$tmp/disk/s" -name '*.tmp-*')
[ -z "$leftovers" ] || fail "temporaries left: $leftovers"
python3 - "$tmp/disk/s" <<'PY' || exit 1
import csv, json, pathlib, sys
for f in pathlib.Path(sys.argv[1]).rglob("*"):
    if not f.is_file():
        continue
    data = f.read_bytes()
    if f.suffix == ".csv":
        rows = list(csv.reader(data.decode().splitlines()))
        if not data.endswith(b"\n") or any(len(r) != len(rows[0]) for r in rows):
            sys.exit(f"FAIL: half-written {f}")
    elif f.suffix == ".json":
        json.loads(data)
    elif f.suffix == ".png" and not data.endswith(b"IEND\xaeB`\x82"):
        sys.exit(f"FAIL: half-written {f}")
PY
mount -o remount,size=64m "$tmp/disk" || fail "cannot grow the tmpfs"
"$grainreel" sweep --resume "$tmp/disk/s" --quiet 2>"$tmp/resume.err" || fail "the resumed sweep failed: $(cat "$tmp/resume.err")"
cp "$tmp/disk/s/sweep.csv" "$tmp/resumed.csv"
cp "$tmp/status.txt" "$tmp/status.kept"
INSIDE

python3 "$(dirname "$0")/../../common/same_table.py" "$tmp/resumed.csv" "$tmp/roomy/sweep.csv" 4
echo "the full disk's status:"
cat "$tmp/status.kept"
echo "PASS"
