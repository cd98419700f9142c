#!/usr/bin/env bash
# Runs the paper scenes (examples/paper/fig1a.toml, fig1b.toml) over seeds 1-8 with the current
# build and writes every number of docs/reproduction.md's tables between the page's markers
# (scripts/reproduce.py). It took 170 s on two shared cores (16 runs of 0.1 s and their relaxations).
#
#   scripts/reproduce.sh [-o DIR] [--seeds 1-8] [--set key=value]... [--page FILE] [--bin GRAINREEL] [--maps]
#
# --maps also runs the reduced crack map and the plate-friction map (examples/studies/
# crack_map_reduced.toml, crack_map_plates.toml; minutes each) and writes their tables and times
# (scripts/crack_map_table.py); --maps-only runs just those.
# DIR (default out/reproduce) keeps the two sweeps, so a second call only redoes what changed.
# --set shortens the scenes for a check (e.g. --set run.duration=0.02); the page then holds
# those numbers, so keep it out of a commit.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$here/out/reproduce"
seeds="1-8"
page="$here/docs/reproduction.md"
bin="$here/build/bin/grainreel"
sets=()
maps=0
paper=1
while [ $# -gt 0 ]; do
  case "$1" in
    -o) out="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --page) page="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --maps) maps=1; shift ;;
    --maps-only) maps=1; paper=0; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "reproduce.sh: no grainreel at $bin (build first, or --bin)" >&2; exit 2; }
if [ "$paper" = 1 ]; then
  for scene in fig1a fig1b; do
    "$bin" sweep "$here/examples/paper/$scene.toml" --seeds "$seeds" ${sets[@]+"${sets[@]}"} -o "$out/$scene" -q
  done
  command="scripts/reproduce.sh --seeds $seeds${sets[*]:+ ${sets[*]}}"
  python3 "$here/scripts/reproduce.py" --page "$page" --command "$command" --version "$("$bin" --version)" \
    "$out/fig1a" "$out/fig1b"
fi
if [ "$maps" = 1 ]; then
  mkdir -p "$out"
  for map in reduced plates; do
    study="examples/studies/crack_map_$map.toml"
    rm -rf "$out/map-$map"
    load="$(cut -d' ' -f1 /proc/loadavg)"
    TIMEFORMAT="%R %U %S"  # bash's time: wall, and the CPU time of the sweep and all its runs
    { time "$bin" sweep "$here/$study" --seeds "$seeds" ${sets[@]+"${sets[@]}"} -o "$out/map-$map" -q 2>&3; } \
      3>&2 2> "$out/map-$map.time"
    echo "$load" >> "$out/map-$map.time"
    python3 "$here/scripts/crack_map_table.py" --page "$page" --name "$map" --time "$out/map-$map.time" \
      --command "grainreel sweep $study --seeds $seeds${sets[*]:+ ${sets[*]}}" "$out/map-$map"
  done
fi
echo "reproduce.sh: wrote the tables of $page"
