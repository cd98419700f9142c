#!/usr/bin/env bash
# Compares the engine's speed at two git revisions on the bench's gas, both in one process.
#
#   bench/compare/compare.sh REV_A REV_B [N CHUNK CHUNKS]...
#   e.g. bench/compare/compare.sh main HEAD "1000 2e5 10" "1000000 2e6 6"
#
# REV may also be WORK: the working tree's src/. Each pair is built in both link orders (A first
# and B first), because where a build sits in memory moves its speed by a few per cent; the
# printed ratio is the geometric mean of the two orders' ratios (B over A: above 1, B is faster).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(git -C "$here" rev-parse --show-toplevel)
[ $# -ge 2 ] || { sed -n 2,9p "$0"; exit 2; }
revA=$1 revB=$2
shift 2
[ $# -gt 0 ] || set -- "1000 2e5 10" "1000000 2e6 6"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

sources() {  # sources REV DIR: the src/ tree of REV in DIR/src
    mkdir -p "$2"
    if [ "$1" = WORK ]; then cp -r "$root/src" "$2/"
    else git -C "$root" archive "$1" src | tar -x -C "$2"; fi
    # Revisions before the gas had a header of its own: the engine's interface is the same.
    [ -f "$2/src/sim/ElasticGas.hpp" ] || cp "$root/src/sim/ElasticGas.hpp" "$2/src/sim/"
}
sources "$revA" "$work/a"
sources "$revB" "$work/b"

flags="-std=c++20 -O3 -fno-math-errno -fno-trapping-math -DNDEBUG -I/usr/include/eigen3"
side() {  # side TAG SRC OBJDIR
    mkdir -p "$3"
    g++ $flags -Dgrainreel=grainreel_$1 -DTAG=$1 -I"$2" -c "$here/variant.cpp" -o "$3/variant.o"
    for f in "$2"/sim/*.cpp; do g++ $flags -Dgrainreel=grainreel_$1 -I"$2" -c "$f" -o "$3/$(basename "$f" .cpp).o"; done
}
link() {  # link OUT: the sides built last
    g++ $flags "$here/compare.cpp" "$work"/objA/*.o "$work"/objB/*.o -o "$1"
}
echo "building $revA and $revB, both orders ..." >&2
side A "$work/a/src" "$work/objA" & side B "$work/b/src" "$work/objB" & wait
link "$work/forward"
rm -rf "$work/objA" "$work/objB"
side A "$work/b/src" "$work/objA" & side B "$work/a/src" "$work/objB" & wait
link "$work/reverse"

for args in "$@"; do
    forward=$("$work/forward" $args)
    reverse=$("$work/reverse" $args)
    echo "$forward"
    echo "$reverse   (reversed: A is $revB)"
    # B/A of each order, overall and by the medians; their geometric means.
    awk -v f="$forward" -v r="$reverse" -v a="$revA" -v b="$revB" 'BEGIN {
        split(f, fw, /B\/A | overall, median | of /); split(r, rv, /B\/A | overall, median | of /)
        printf "  %s over %s: %.3f overall, %.3f by the medians\n", b, a, sqrt(fw[2] / rv[2]), sqrt(fw[3] / rv[3])
    }'
done
