#!/bin/sh
# floor_ab.sh OLD_LIB [ROUNDS] [ROWS...] — the llvmpipe floor rows
# (bench_floor.cpp) of an old build against this tree's, alternated in one
# run, row by row (old row, new row, next row ...; ROUNDS times, default 5):
# OLD_LIB is a saved lib/libshadelab.a of the old build (cp
# lib/libshadelab.a /tmp/x.a before changing code). ROWS: floor_scenes()
# indices (default all). Prints per row the median over rounds of each
# run's median frame ms, old and new, new/old, and the new run's stages.
# BENCH_FLAGS passes options to both (e.g. BENCH_FLAGS="-t 1 --cpu": one
# thread, CPU time per frame, which a busy machine inflates far less).
set -e
old_lib=$1
rounds=${2:-5}
shift 2 || shift $#
rows=${*:-0 1 2 3 4 5 6 7}
. tests/bench/ab_build.sh
ab_build floor_ab.sh "$old_lib" bench_floor bench-floor
out=$(mktemp)
i=0
while [ $i -lt "$rounds" ]; do
    for row in $rows; do
        bin/bench-floor-old $BENCH_FLAGS $row 2>/dev/null | sed 's/^/old /' >>"$out"
        bin/bench-floor $BENCH_FLAGS $row 2>/dev/null | sed 's/^/new /' >>"$out"
    done
    i=$((i + 1))
done
awk '
{ ms[$1" "$2] = ms[$1" "$2] " " $3; st[$1" "$2] = $4" "$5" "$6" "$7; if (!($2 in seen)) { seen[$2] = 1; order[n++] = $2 } }
function median(s,   a, k, m, i, j, t) {
    k = split(s, a, " ")
    for (i = 2; i <= k; ++i) for (j = i; j > 1 && a[j - 1] + 0 > a[j] + 0; --j) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    m = (k % 2) ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2; return m
}
END {
    printf "%-4s %10s %10s %9s   %s\n", "row", "old ms", "new ms", "new/old", "new: xform clip raster shade (last round)"
    for (i = 0; i < n; ++i) {
        r = order[i]; o = median(ms["old " r]); w = median(ms["new " r])
        printf "%-4s %10.2f %10.2f %9.3f   %s\n", r, o, w, w / o, st["new " r]
    }
}' "$out"
rm -f "$out"
