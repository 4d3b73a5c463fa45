#!/usr/bin/env bash
# vectorised_loops.sh [--table] — a guard on the loops g++ vectorises.
#
# The span loops of the shading, texture and raster stages are fast only
# while g++ vectorises them, and a harmless-looking edit can stop it
# silently: a bool-to-float cast written as static_cast<float>(c) instead of
# the select c ? 1.0f : 0.0f stopped every add_light loop from vectorising
# and made the traced frames 1.3-3.8x slower, with every test still green.
# This compiles each source file of tests/vectorised_loops.txt with the
# release flags and -fopt-info-vec-optimized, counts the loops g++ reports
# vectorised, grouped by the file the loop is written in (a header's loops
# are counted in each file that instantiates them), and fails a row whose
# count fell below the table's. One row is one test.
#
# The table is a floor, like the golden images: lower a number only on
# purpose (a loop removed or replaced by explicit lanes) and say why in
# the commit; raise it when loops are added. A count also falls when g++
# inlines a function into fewer callers (one shared out-of-line copy
# instead of several inlined ones, each counted): compare the loops line
# by line, old tree against new, before lowering a row (`--lines FILE`
# prints one file's vectorised loops per source line). `--table` prints the current
# counts in the table's format (make vectorised-loops-table).
#
# Environment: VEC_COMPILE, the compiler and flags (the Makefile passes
# "$(CXX) $(INCLUDES) $(CXXFLAGS)"). Ends with "N passed, N failed".
set -u
cd "$(dirname "$0")/.." || exit 2
table=${VEC_TABLE:-tests/vectorised_loops.txt}
compile=${VEC_COMPILE:?VEC_COMPILE must hold the compiler and flags}

# "LOOP_FILE COUNT" lines for one source file.
counts_of() {
    $compile -c "$1" -o /dev/null -fopt-info-vec-optimized 2>&1 |
        sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: optimized: loop vectorized.*/\1/p' | sort | uniq -c |
        awk '{ print $2, $1 }'
}

if [ "${1:-}" = --lines ]; then
    $compile -c "$2" -o /dev/null -fopt-info-vec-optimized 2>&1 |
        sed -n 's/^\([^:]*:[0-9]*\):[0-9]*: optimized: loop vectorized.*/\1/p' | sort | uniq -c
    exit 0
fi

sources=$(grep -v '^#' "$table" | awk 'NF == 3 { print $1 }' | sort -u)
# Every source file compiled once, in parallel, its counts into $tmp.
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
export compile tmp; export -f counts_of
printf '%s\n' $sources | xargs -P "$(nproc)" -n 1 bash -c 'counts_of "$0" > "$tmp/$(echo "$0" | tr / _)"'
got_of() { cat "$tmp/$(echo "$1" | tr / _)"; }

if [ "${1:-}" = --table ]; then
    echo "# source file, file the loops are written in, loops vectorised at least"
    for src in $sources; do
        got_of "$src" | while read -r file n; do
            case $file in /usr/*) continue ;; esac  # the standard library's loops are not ours
            echo "$src $file $n"
        done
    done
    exit 0
fi

passed=0; failed=0
while read -r src file want; do
    n=$(got_of "$src" | awk -v f="$file" '$1 == f { print $2 }')
    n=${n:-0}
    if [ "$n" -ge "$want" ]; then
        passed=$((passed + 1))
        note=""; [ "$n" -gt "$want" ] && note=" (more than the table: raise it)"
        echo "ok     $src: $n loops of $file vectorised, at least $want$note"
    else
        failed=$((failed + 1))
        echo "FAILED $src: $n loops of $file vectorised, the table wants at least $want"
    fi
done < <(grep -v '^#' "$table" | awk 'NF == 3')
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
