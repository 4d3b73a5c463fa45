#!/usr/bin/env bash
# Runs each GoogleTest binary given, from the repository root (tests find
# ../shared/models/ by that relative path), and ends with one line
# "N passed, N failed" summed over all of them. An argument TEST:CLI runs
# TEST with SHADELAB_BIN=CLI (the CLI binary the end-to-end tests drive).
# An argument fuzz:BIN:CORPUS:SEEDS runs the libFuzzer target BIN for
# $FUZZ_SECONDS (default 30; 0 only replays them) over CORPUS (kept, grows)
# and SEEDS; the run counts as one test, failed on any crash, leak or
# sanitizer report (the corpus grows across runs; `make clean` resets it).
# An argument script:PATH runs a script that ends with its own line
# "N passed, N failed" (tests/vectorised_loops.sh) and adds its counts.
set -u
cd "$(dirname "$0")/.." || exit 2
passed=0; failed=0; status=0
for arg in "$@"; do
    if [ "${arg%%:*}" = fuzz ]; then
        IFS=: read -r _ bin corpus seeds <<< "$arg"
        secs=${FUZZ_SECONDS:-30}
        limit=-max_total_time=$secs
        [ "$secs" = 0 ] && limit=-runs=0  # 0: only replay the corpus and seeds
        echo "== $bin (libFuzzer, $secs s)"
        mkdir -p "$corpus" build/fuzz/crashes
        log=build/fuzz/$(basename "$bin").log
        if "$bin" "$limit" -timeout=20 -rss_limit_mb=2048 -max_len=16384 \
               -print_final_stats=0 -artifact_prefix="build/fuzz/crashes/$(basename "$bin")-" \
               "$corpus" "$seeds" >"$log" 2>&1; then
            passed=$((passed + 1)); grep -E '^Done|^#[0-9]+.*DONE' "$log" | tail -1
        else
            failed=$((failed + 1)); status=1
            tail -40 "$log"; echo "$bin: FAILED (full log: $log; input kept in build/fuzz/crashes/)"
        fi
        continue
    fi
    log=$(mktemp)
    if [ "${arg%%:*}" = script ]; then
        name=${arg#script:}
        echo "== $name"
        "$name" 2>&1 | tee "$log"
        rc=${PIPESTATUS[0]}
        pass_pattern='^\([0-9]*\) passed, [0-9]* failed$'
        fail_pattern='^[0-9]* passed, \([0-9]*\) failed$'
    else
        name=${arg%%:*}
        cli=bin/shadelab
        [ "$arg" != "$name" ] && cli=${arg#*:}
        echo "== $name (CLI: $cli)"
        SHADELAB_BIN=$cli SHADELAB_CHECK_INVARIANTS=1 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
            "$name" --gtest_brief=1 2>&1 | tee "$log"
        rc=${PIPESTATUS[0]}
        pass_pattern='^\[  PASSED  \] \([0-9]*\) test.*'
        fail_pattern='^\[  FAILED  \] \([0-9]*\) test.*'
    fi
    p=$(sed -n "s/$pass_pattern/\\1/p" "$log" | tail -1)
    f=$(sed -n "s/$fail_pattern/\\1/p" "$log" | tail -1)
    p=${p:-0}; f=${f:-0}
    if [ "$rc" != 0 ] && [ "$f" = 0 ]; then f=1; echo "$name exited with $rc"; fi
    passed=$((passed + p)); failed=$((failed + f))
    [ "$rc" = 0 ] || status=1
    rm -f "$log"
done
echo "$passed passed, $failed failed"
exit $status
