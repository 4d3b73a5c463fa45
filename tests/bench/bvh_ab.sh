#!/bin/sh
# bvh_ab.sh OLD_LIB OLD_REV [ROUNDS] — the BVH's ray rates in thread CPU time
# (bench_bvh_cpu.cpp) of an old build against this tree's, alternated in
# one run: old, new, old, new ... ROUNDS times (default 7) for the sphere
# rows and for the koala and bunny shadow rays. OLD_LIB is a saved
# lib/libshadelab.a of the old build, OLD_REV its git revision (the driver
# is compiled against that revision's headers, since the tree's internal
# layout may differ). Prints each build's median over rounds, per column.
set -e
old_lib=$1
old_rev=$2
rounds=${3:-7}
[ -f "$old_lib" ] && [ -n "$old_rev" ] || { echo "usage: bvh_ab.sh OLD_LIB OLD_REV [ROUNDS]" >&2; exit 2; }
make -s lib/libshadelab.a
old_src=$(mktemp -d)
git archive "$old_rev" src include | tar -x -C "$old_src"
flags="-std=c++20 -O3 -pthread -march=x86-64-v3 -fno-math-errno -fno-trapping-math -I/usr/include/stb"
libs="-ltinyobjloader_double -lstb -ldeflate -lisal -pthread"
mkdir -p bin
g++ $flags -I"$old_src/include" -I"$old_src/src" tests/bench/bench_bvh_cpu.cpp "$old_lib" $libs -o bin/bench-bvh-cpu-old
g++ $flags -Iinclude -Isrc tests/bench/bench_bvh_cpu.cpp lib/libshadelab.a $libs -o bin/bench-bvh-cpu
rm -rf "$old_src"
out=$(mktemp)
for w in sphere ../shared/models/koala/koala.obj ../shared/models/bunny/stanford-bunny.obj; do
    arg=$w
    [ "$w" = sphere ] && arg=
    [ -z "$arg" ] || [ -f "$arg" ] || continue
    i=0
    while [ $i -lt "$rounds" ]; do
        for b in old new; do
            bin_name=bin/bench-bvh-cpu
            [ $b = old ] && bin_name=bin/bench-bvh-cpu-old
            echo "$b $(basename "$w" .obj) $($bin_name $arg)" >>"$out"
        done
        i=$((i + 1))
    done
done
awk '
function median(s,   a, k, i, j, t) {
    k = split(s, a, " ")
    for (i = 2; i <= k; ++i) for (j = i; j > 1 && a[j - 1] + 0 > a[j] + 0; --j) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    return (k % 2) ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2
}
{ for (f = 3; f + 1 <= NF; f += 2) { if ($f ~ /^\(/) break; key = $2 " " $f; v[$1 " " key] = v[$1 " " key] " " $(f + 1); if (!(key in seen)) { seen[key] = 1; order[n++] = key } } }
END {
    printf "%-36s %9s %9s %8s\n", "workload, Mrays/s (CPU time)", "old", "new", "new/old"
    for (i = 0; i < n; ++i) { o = median(v["old " order[i]]); w = median(v["new " order[i]]); printf "%-36s %9.3f %9.3f %8.3f\n", order[i], o, w, w / o }
}' "$out"
rm -f "$out"
