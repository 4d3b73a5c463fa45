#!/usr/bin/env bash
# flags_stamp.sh — a guard on the Makefile's flags stamps (build/FLAVOUR/.flags).
#
# Every object depends on its flavour's stamp, which holds the exact compile
# flags and is rewritten only when they change. Without it `make
# ARCH=x86-64-v4` in a built tree linked the old v3 objects, silently. This
# runs the repository's Makefile (make -f) in a scratch tree whose only
# source is one tiny probe file, whose object names the instruction set it
# was compiled for (__AVX512F__ or not), and checks, one test per line:
# a second make compiles nothing and rewrites no stamp; a changed ARCH,
# FP_CONTRACT or per-file flag (KERNEL_SCHEDULE, in FILE_FLAGS_TABLE)
# recompiles, and the object then holds the new ISA's symbol; the same for
# the asan flavour, and for the fuzz one where clang++-14 is installed.
# Takes a few seconds. Ends with "N passed, N failed".
set -u
# A make that runs this (make test) must not pass on its options (-s, -j, ARCH=...).
unset MAKEFLAGS MFLAGS MAKEOVERRIDES MAKELEVEL
cd "$(dirname "$0")/.." || exit 2
makefile=$PWD/Makefile
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/src/base"
cat >"$scratch/src/base/stamp_probe.cpp" <<'EOF'
#ifdef __AVX512F__
int stamp_probe_avx512() { return 4; }
#else
int stamp_probe_no_avx512() { return 3; }
#endif
EOF
passed=0; failed=0

# make in the scratch tree with the repository's Makefile; its output in $log.
log=$scratch/make.log
run_make() { make --no-print-directory -f "$makefile" -C "$scratch" "$@" >"$log" 2>&1; }
compiled() { grep -q -- '-c src/base/stamp_probe.cpp' "$log"; }
has_symbol() { nm "$scratch/$1" | grep -q " T _Z$((${#2}))$2v\$"; }
check() {  # check NAME COMMAND...: one test
    if "${@:2}"; then passed=$((passed + 1)); echo "ok   $1"
    else failed=$((failed + 1)); echo "FAIL $1"; sed 's/^/     /' "$log"; fi
}

# One flavour: OBJECT, then any extra make arguments every run needs.
flavour() {
    local object=$1 name
    name=${object#build/}; name=${name%%/*}
    shift
    local stamp=$scratch/build/$name/.flags
    run_make "$@" "$object"
    check "$name: first build compiles" compiled
    check "$name: v3 object" has_symbol "$object" stamp_probe_no_avx512
    check "$name: stamp written" test -s "$stamp"
    local before
    before=$(stat -c %Y.%i "$stamp" 2>/dev/null; md5sum <"$stamp")
    sleep 1.1  # so a rewritten stamp would have a later mtime
    run_make "$@" "$object"
    check "$name: unchanged flags compile nothing" eval '! compiled'
    check "$name: unchanged flags keep the stamp" test "$before" = "$(stat -c %Y.%i "$stamp" 2>/dev/null; md5sum <"$stamp")"
    run_make "$@" ARCH=x86-64-v4 "$object"
    check "$name: ARCH=x86-64-v4 recompiles" compiled
    check "$name: v4 object" has_symbol "$object" stamp_probe_avx512
    run_make "$@" ARCH=x86-64-v4 "$object"
    check "$name: ARCH=x86-64-v4 again compiles nothing" eval '! compiled'
    run_make "$@" FP_CONTRACT=off "$object"
    check "$name: FP_CONTRACT=off recompiles" compiled
    check "$name: back to a v3 object" has_symbol "$object" stamp_probe_no_avx512
    run_make "$@" FP_CONTRACT=off KERNEL_SCHEDULE=-fschedule-insns "$object"
    check "$name: a changed per-file flag recompiles" compiled
}

flavour build/rel/src/base/stamp_probe.o
# The library: a second make -s prints nothing and leaves the archive alone.
run_make -s lib/libshadelab.a
archive_time=$(stat -c %Y "$scratch/lib/libshadelab.a")
sleep 1.1
run_make -s lib/libshadelab.a
check "rel: second make -s prints nothing" test ! -s "$log"
check "rel: second make keeps the library" test "$archive_time" = "$(stat -c %Y "$scratch/lib/libshadelab.a")"
flavour build/asan/src/base/stamp_probe.o
if command -v clang++-14 >/dev/null; then
    flavour build/fuzz/src/base/stamp_probe.o
else
    echo "skip fuzz: clang++-14 is not installed"
fi
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
