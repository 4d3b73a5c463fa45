#!/bin/sh
# traced_ab.sh OLD_LIB [ROUNDS] [FRAMES] — the traced rows (bench_traced.cpp)
# of an old build against this tree's, alternated in one run, row by row
# (old row, new row, next row ...; ROUNDS times, default 5): OLD_LIB is a
# saved lib/libshadelab.a of the old build (cp lib/libshadelab.a /tmp/x.a
# before changing code). FRAMES: timed frames per run at least (default 5).
# Prints the median over rounds of each run's median frame ms, old and new,
# new/old, and each build's ratio to its own "plain" row; the per-round
# medians go to stderr.
set -e
old_lib=$1
rounds=${2:-5}
frames=${3:-5}
. tests/bench/ab_build.sh
ab_build traced_ab.sh "$old_lib" bench_traced bench-traced
out=$(mktemp)
i=0
while [ $i -lt "$rounds" ]; do
    for row in plain hard rect soft glass; do
        bin/bench-traced-old -n "$frames" $row | sed 's/^/old /' >>"$out"
        bin/bench-traced -n "$frames" $row | sed 's/^/new /' >>"$out"
    done
    i=$((i + 1))
done
awk '
{ ms[$1" "$2] = ms[$1" "$2] " " $3; if (!($2 in seen)) { seen[$2] = 1; order[n++] = $2 } }
function median(s,   a, k, m, i, j, t) {
    k = split(s, a, " ")
    for (i = 2; i <= k; ++i) for (j = i; j > 1 && a[j - 1] + 0 > a[j] + 0; --j) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    m = (k % 2) ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2; return m
}
END {
    po = median(ms["old plain"]); pn = median(ms["new plain"])
    printf "%-6s %10s %10s %9s %9s %9s\n", "row", "old ms", "new ms", "new/old", "old/plain", "new/plain"
    for (i = 0; i < n; ++i) {
        r = order[i]; o = median(ms["old " r]); w = median(ms["new " r])
        printf "%-6s %10.2f %10.2f %9.3f %9.2f %9.2f\n", r, o, w, w / o, o / po, w / pn
        print "  old:" ms["old " r] > "/dev/stderr"; print "  new:" ms["new " r] > "/dev/stderr"
    }
}' "$out"
rm -f "$out"
