#!/usr/bin/env python3
"""Whether two CSV tables (sweep.csv, tradeoff.csv) hold the same rows, column for column, leaving
out the columns that measure wall-clock time or the bookkeeping of how a run got there.

usage: same_table.py OURS THEIRS ROWS [--also-ignore COLUMN,...]
Exits 0 when both have ROWS rows and equal cells; else prints each differing cell and exits 1.
"""
import csv
import sys

# Wall-clock timings, and how a run got its result (checkpoints, resumption, a shared relaxation).
BOOKKEEPING = {"wall_seconds", "relax_wall_seconds", "events_per_second", "checkpoints", "checkpoint_bytes",
               "checkpoint_seconds", "checkpoint_seconds_max", "resumed_from", "relaxed_from"}


def table(path, ignore):
    with open(path, newline="") as f:
        return [{k: v for k, v in row.items() if k not in ignore} for row in csv.DictReader(f)]


def main(argv):
    if len(argv) not in (4, 6) or (len(argv) == 6 and argv[4] != "--also-ignore"):
        sys.exit(__doc__)
    ignore = BOOKKEEPING | (set(argv[5].split(",")) if len(argv) == 6 else set())
    ours, theirs, rows = table(argv[1], ignore), table(argv[2], ignore), int(argv[3])
    if len(ours) == rows and ours == theirs:
        print(f"{argv[1]} equals {argv[2]}: {rows} rows")
        return 0
    print(f"FAIL: {argv[1]} ({len(ours)} rows) differs from {argv[2]} ({len(theirs)} rows; {rows} expected)",
          file=sys.stderr)
    for a, b in zip(ours, theirs):
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                print(f"  {a.get('run', a.get('value'))}: {k}: {a.get(k)!r} against {b.get(k)!r}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
