#!/usr/bin/env python3
"""metrics.csv of two tests/structure/two_fits.sh outputs, equal outside the timing columns
(any column whose name has `second`, `wall` or `time`): every column of the first is in the
second with the same values; columns only the second has (a new named metric) are listed.
Prints SAME/DIFF per config, exits 1 on any difference or missing column."""
import csv
import glob
import os
import sys

a, b = sys.argv[1], sys.argv[2]
bad = n = 0
for d in sorted(os.listdir(a)):
    pa = glob.glob(f"{a}/{d}/*/metrics.csv")
    if not pa:
        continue
    pb = glob.glob(f"{b}/{d}/*/metrics.csv")
    if not pb:
        print("MISSING", d)
        bad += 1
        continue
    ra, rb = list(csv.reader(open(pa[0]))), list(csv.reader(open(pb[0])))
    ha, hb = ra[0], rb[0]
    lost = [h for h in ha if h not in hb]
    if lost:
        print("COLUMNS LOST", d, lost)
        bad += 1
        continue
    timing = [h for h in ha if any(t in h for t in ("second", "wall", "time"))]
    keep = [h for h in ha if h not in timing]
    at = {h: i for i, h in enumerate(hb)}
    ok = len(ra) == len(rb) and all(
        [r[ha.index(h)] for h in keep] == [s[at[h]] for h in keep] for r, s in zip(ra[1:], rb[1:])
    )
    n += 1
    added = [h for h in hb if h not in ha]
    print(("SAME " if ok else "DIFF ") + d, len(ra) - 1, "rows, ignored", timing, "added", added)
    bad += not ok
print(n, "compared,", bad, "differ")
sys.exit(1 if bad else 0)
