#!/usr/bin/env bash
# Runs each GoogleTest binary given, from the repository root (tests find
# ../shared/models/ by that relative path), and ends with one line
# "N passed, N failed" summed over all of them. An argument TEST:CLI runs
# TEST with SHADELAB_BIN=CLI (the CLI binary the end-to-end tests drive).
set -u
cd "$(dirname "$0")/.." || exit 2
passed=0; failed=0; status=0
for arg in "$@"; do
    bin=${arg%%:*}
    cli=bin/shadelab
    [ "$arg" != "$bin" ] && cli=${arg#*:}
    echo "== $bin (CLI: $cli)"
    log=$(mktemp)
    SHADELAB_BIN=$cli ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "$bin" --gtest_brief=1 2>&1 | tee "$log"
    rc=${PIPESTATUS[0]}
    p=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' "$log" | tail -1)
    f=$(sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' "$log" | tail -1)
    p=${p:-0}; f=${f:-0}
    if [ "$rc" != 0 ] && [ "$f" = 0 ]; then f=1; echo "$bin exited with $rc"; fi
    passed=$((passed + p)); failed=$((failed + f))
    [ "$rc" = 0 ] || status=1
    rm -f "$log"
done
echo "$passed passed, $failed failed"
exit $status
