# ab_build.sh — sourced by floor_ab.sh and traced_ab.sh: builds
# bin/NAME-old against OLD_LIB and bin/NAME against this tree's
# lib/libshadelab.a from the same source tests/bench/SRC.cpp.
#   ab_build SCRIPT OLD_LIB SRC NAME
# OLD_ARCH / NEW_ARCH (default x86-64-v3, the Makefile's ARCH): the -march
# each bench binary is compiled with, which must be its library's, e.g.
# OLD_ARCH=x86-64-v3 NEW_ARCH=x86-64-v4 in a tree built with
# `make ARCH=x86-64-v4` to time v4 against a saved v3 library.
ab_build() {
    [ -f "$2" ] || { echo "$1: no old library '$2'" >&2; exit 2; }
    make -s ${NEW_ARCH:+"ARCH=$NEW_ARCH"} lib/libshadelab.a
    ab_common="-std=c++20 -O3 -pthread -Iinclude -Isrc"
    ab_libs="-ltinyobjloader_double -lstb -ldeflate -lisal -pthread"
    mkdir -p bin
    g++ $ab_common -march=${OLD_ARCH:-x86-64-v3} "tests/bench/$3.cpp" "$2" $ab_libs -o "bin/$4-old"
    g++ $ab_common -march=${NEW_ARCH:-x86-64-v3} "tests/bench/$3.cpp" lib/libshadelab.a $ab_libs -o "bin/$4"
}
