# ab_build.sh — sourced by floor_ab.sh and traced_ab.sh: builds
# bin/NAME-old against OLD_LIB and bin/NAME against this tree's
# lib/libshadelab.a from the same source tests/bench/SRC.cpp.
#   ab_build SCRIPT OLD_LIB SRC NAME
ab_build() {
    [ -f "$2" ] || { echo "$1: no old library '$2'" >&2; exit 2; }
    make -s lib/libshadelab.a
    ab_flags="-std=c++20 -O3 -pthread -march=x86-64-v3 -Iinclude -Isrc"
    ab_libs="-ltinyobjloader_double -lstb -ldeflate -pthread"
    mkdir -p bin
    g++ $ab_flags "tests/bench/$3.cpp" "$2" $ab_libs -o "bin/$4-old"
    g++ $ab_flags "tests/bench/$3.cpp" lib/libshadelab.a $ab_libs -o "bin/$4"
}
