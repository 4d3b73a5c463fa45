# shadelab — plain make. `make demo` renders the showcase, `make test` runs every test.
# Both first install any missing Debian package (apt-get, through sudo when not root).

CXX      ?= g++
PACKAGES := g++ make libglm-dev libstb-dev libtinyobjloader-dev libgtest-dev libdeflate-dev libisal-dev
# -Wno-restrict: g++ 12 at -O3 reports a false -Wrestrict inside
# std::string's own char_traits (GCC bug 105329); no other warning is off.
WARN     := -Wall -Wextra -Werror -Wno-restrict
INCLUDES := -Iinclude -Isrc -I/usr/include/stb
CPPFLAGS := $(INCLUDES) -MMD -MP
# -fno-math-errno: sqrt may not set errno, so it is one instruction and the
# span loops vectorise; -fno-trapping-math: selects may be evaluated on both
# sides. Neither changes a computed value (this is not -ffast-math: no
# reassociation, NaN/Inf keep their IEEE meaning).
# The floating-point model, explicit. ARCH is pinned (not -march=native):
# one instruction set for every machine, so the same source is the same
# binary and the same bits everywhere; x86-64-v3 is AVX2 + FMA, which
# every machine of this kind has. a*b+c is fused into one FMA where g++
# finds it (-ffp-contract=fast, g++'s default, said out loud): each FMA
# rounds once, identically on every CPU that runs this code. Unfused
# (-ffp-contract=off) was measured at 1.45x the frame time of the
# full-image Phong frame (make bench), so it is not used. The golden images
# (tests/golden/) are exact under this model. `make ARCH=native` builds for
# the host (faster where it has AVX-512, and then the goldens may differ).
ARCH     ?= x86-64-v3
FP_CONTRACT ?= fast
FP_MODEL := -march=$(ARCH) -ffp-contract=$(FP_CONTRACT)
MATH     := -fno-math-errno -fno-trapping-math $(FP_MODEL)
CXXFLAGS := -std=c++20 -O3 -pthread $(MATH) $(WARN)
LDLIBS   := -ltinyobjloader_double -lstb -ldeflate -lisal -pthread
# The sanitizer build is optimised like the release one (-O3): g++ fuses
# a*b+c into FMAs only from -O2 on, so an -O1 build computed other last bits
# and the golden images did not match it (3 of 30, up to 20 levels on a
# pixel whose shadow ray flipped). At -O3 both builds give the same bytes.
SANFLAGS := -std=c++20 -O3 -g -pthread $(MATH) $(WARN) -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

# The library's stages, one folder each, lowest first (README, "Architecture").
STAGES   := base scene raster trace shade render report
LIB_SRC  := $(foreach d,$(STAGES),$(wildcard src/$(d)/*.cpp))
CLI_SRC  := $(wildcard src/cli/*.cpp)
TEST_SRC := $(wildcard tests/*.cpp)
# CLI code the tests link too (the bench's child-process memory probe).
TESTED_CLI_SRC := src/cli/bench_load.cpp

# Objects mirror the source tree under build/FLAVOUR/: src/scene/obj_load.cpp
# -> build/rel/src/scene/obj_load.o (rel: optimised, asan: sanitizers, fuzz:
# clang with libFuzzer instrumentation).
objects   = $(patsubst %.cpp,build/$(1)/%.o,$(2))
LIB_OBJ  := $(call objects,rel,$(LIB_SRC))
CLI_OBJ  := $(call objects,rel,$(CLI_SRC))
TEST_OBJ := $(call objects,rel,$(TEST_SRC) $(TESTED_CLI_SRC))
ASAN_OBJ := $(call objects,asan,$(LIB_SRC) $(TEST_SRC) $(TESTED_CLI_SRC))
ASAN_CLI_OBJ := $(call objects,asan,$(LIB_SRC) $(CLI_SRC))

.PHONY: all deps demo test test-fast bench report clean goldens
.DELETE_ON_ERROR:
MAKEFLAGS += -j$(shell nproc)

all: deps lib/libshadelab.a bin/shadelab

# Install what a fresh Debian/Ubuntu machine lacks of the packages $(1) (a
# no-op when all is there): dpkg -s to check, apt-get through sudo when not root.
define install_missing
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
endef

deps:
	$(call install_missing,$(PACKAGES))

# One compile rule per flavour, from one template: $(1) flavour, $(2)
# compiler, $(3) flags, $(4) extra order-only prerequisites.
# Every object also depends on its flavour's flags stamp, build/FLAVOUR/.flags:
# the compiler's name and version, every flag of the flavour's compile line
# and the per-file flags (FILE_FLAGS_TABLE, below). Its rule runs on every
# make (FORCE) but rewrites the file only when that text changed, so `make
# ARCH=x86-64-v4` or FP_CONTRACT=off in a built tree recompiles the flavour's
# objects, and an unchanged make leaves everything as it was (test:
# tests/flags_stamp.sh, `make check-flags-stamp`).
define compile_rule
build/$(1)/.flags: FORCE | deps $(4)
	@mkdir -p $$(@D)
	@{ printf '%s\n' '$$(subst ','\'',$(2) $$(CPPFLAGS) $(3) $$(FILE_FLAGS) | $$(FILE_FLAGS_TABLE))'; $(2) --version | head -1; } > $$@.new
	@if cmp -s $$@.new $$@; then rm -f $$@.new; else mv -f $$@.new $$@; fi
build/$(1)/%.o: %.cpp build/$(1)/.flags | deps $(4)
	@mkdir -p $$(@D)
	$(2) $$(CPPFLAGS) $(3) $$(FILE_FLAGS) -c $$< -o $$@
endef
.PHONY: FORCE
FORCE:
$(eval $(call compile_rule,rel,$$(CXX),$$(CXXFLAGS)))
$(eval $(call compile_rule,asan,$$(CXX),$$(SANFLAGS)))

# Flags of single files (FILE_FLAGS). shade.cpp's lane kernels are compiled
# with g++'s first instruction scheduler, register-pressure aware, which x86
# builds leave off: it interleaves the lights' divide and square-root chains
# (src/shade/shade.cpp says why). It reorders, it computes nothing else: the
# same bits (test Kernel.ScheduledKernelsGiveTheSameBits). The clang fuzz
# build has no such pass and keeps its order. sampled_light.cpp's area-light
# sample kernels likewise: one sample's weight, direction and lobe are a
# chain of five divides and square roots, and the scheduler interleaves two
# groups of points' chains (same bits: SampledLanes.*). bvh_area.cpp's
# soft-shadow packet loop (bvh_lanes.hpp) too: its per-packet divisions
# (1/dir, the shear) overlap the box tests (same answers: BvhArea.*).
# file_flags (SOURCE without .cpp, FLAGS) sets them for the rel and asan
# objects and adds them to FILE_FLAGS_TABLE, which the flags stamps hold.
KERNEL_SCHEDULE := -fschedule-insns -fsched-pressure
file_flags = $(eval build/rel/$(1).o build/asan/$(1).o: FILE_FLAGS := $(2))$(eval FILE_FLAGS_TABLE += $(1): $(2);)
$(call file_flags,src/shade/shade,$(KERNEL_SCHEDULE))
$(call file_flags,src/shade/sampled_light,$(KERNEL_SCHEDULE))
$(call file_flags,src/trace/bvh_area,$(KERNEL_SCHEDULE))

lib/libshadelab.a: $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

bin/shadelab: $(CLI_OBJ) lib/libshadelab.a
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(CLI_OBJ) lib/libshadelab.a $(LDLIBS) -o $@

bin/shadelab-tests: $(TEST_OBJ) lib/libshadelab.a
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(TEST_OBJ) lib/libshadelab.a -lgtest -lgtest_main $(LDLIBS) -o $@

bin/shadelab-tests-asan: $(ASAN_OBJ)
	@mkdir -p $(@D)
	$(CXX) $(SANFLAGS) $(ASAN_OBJ) -lgtest -lgtest_main $(LDLIBS) -o $@

# The CLI built with the sanitizers, for the sanitizer run of the CLI tests.
bin/shadelab-asan: $(ASAN_CLI_OBJ)
	@mkdir -p $(@D)
	$(CXX) $(SANFLAGS) $(ASAN_CLI_OBJ) $(LDLIBS) -o $@

# ---------------------------------------------------------------- fuzzing (hostile input)
# libFuzzer targets for the scene parser, the OBJ/MTL loader and the image
# decoder, built with clang and ASan+UBSan into build/fuzz/. `make fuzz`
# builds and runs each for FUZZ_SECONDS; `make test` runs them too (each
# counts as one test).
# The seed corpus is copied from models/ and ../shared/models/edge/ at run
# time; an OBJ seed is "OBJ text, NUL, its MTL text" (tests/fuzz/fuzz_obj.cpp);
# the image seeds are the shared models' textures and the tiny images of
# tests/fuzz/images/ (one per format and PNG colour type).
FUZZ_PACKAGES := clang-14 libclang-rt-14-dev
FUZZ_CXX      := clang++-14
FUZZ_SECONDS  ?= 30
FUZZ_FLAGS    := -std=c++20 -O1 -g -pthread $(MATH) -Wall -Wextra -Werror \
                 -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_NAMES    := scene obj image
FUZZ_LIB_OBJ  := $(call objects,fuzz,$(LIB_SRC))
FUZZ_BINS     := $(FUZZ_NAMES:%=bin/fuzz_%)
# tests/run_all.sh runs an argument fuzz:BIN:CORPUS:SEEDS as one libFuzzer run.
FUZZ_RUNS     := $(foreach n,$(FUZZ_NAMES),fuzz:bin/fuzz_$(n):build/fuzz/corpus/$(n):build/fuzz/seed/$(n))
EDGE_MODELS   := ../shared/models/edge
IMAGE_SEEDS   := $(wildcard ../shared/models/spider/*.jpg ../shared/models/spot/*.png)

.PHONY: fuzz fuzz-deps fuzz-seeds
.SECONDARY: $(FUZZ_LIB_OBJ) $(FUZZ_NAMES:%=build/fuzz/tests/fuzz/fuzz_%.o)  # keep the objects: rebuild only what changed

fuzz-deps:
	$(call install_missing,$(FUZZ_PACKAGES))

$(eval $(call compile_rule,fuzz,$$(FUZZ_CXX),$$(FUZZ_FLAGS) -fsanitize=fuzzer-no-link,fuzz-deps))
bin/fuzz_%: build/fuzz/tests/fuzz/fuzz_%.o $(FUZZ_LIB_OBJ)
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_FLAGS) -fsanitize=fuzzer $^ $(LDLIBS) -o $@

# Seeds: the scene files; each OBJ with its MTL appended after a NUL, its
# mtllib renamed to the in.mtl the target writes.
fuzz-seeds:
	@rm -rf build/fuzz/seed && mkdir -p build/fuzz/seed/scene build/fuzz/seed/obj
	@cp models/*.scn build/fuzz/seed/scene/
	@for f in models/*.obj $(wildcard $(EDGE_MODELS)/*.obj); do \
	  d=$$(dirname $$f); mtl=$$(sed -n 's/^mtllib[ \t]*//p' $$f | tr -d '\r' | head -1); \
	  { sed 's/^mtllib.*/mtllib in.mtl/' $$f; printf '\0'; [ -n "$$mtl" ] && cat "$$d/$$mtl" 2>/dev/null; true; } \
	    > build/fuzz/seed/obj/$$(basename $$f); \
	done
	@mkdir -p build/fuzz/seed/image
	@cp tests/fuzz/images/* $(IMAGE_SEEDS) build/fuzz/seed/image/

fuzz: $(FUZZ_BINS) fuzz-seeds
	@FUZZ_SECONDS=$(FUZZ_SECONDS) tests/run_all.sh $(FUZZ_RUNS)

-include $(FUZZ_LIB_OBJ:.o=.d) $(FUZZ_NAMES:%=build/fuzz/tests/fuzz/fuzz_%.d)
# ---------------------------------------------------------------- end of fuzzing

# Every test, optimised and then under AddressSanitizer + UBSan (the CLI
# tests then drive bin/shadelab-asan); the last line is "N passed, N failed"
# summed over both runs.
# Then the guard on vectorised loops (tests/vectorised_loops.sh: one test
# per row of tests/vectorised_loops.txt) and the one on the flags stamps
# (tests/flags_stamp.sh, also `make check-flags-stamp`).
VEC_COMPILE := $(CXX) $(INCLUDES) $(CXXFLAGS)
test: all bin/shadelab-tests bin/shadelab-tests-asan bin/shadelab-asan $(FUZZ_BINS) fuzz-seeds
	@FUZZ_SECONDS=$(FUZZ_SECONDS) VEC_COMPILE="$(VEC_COMPILE)" tests/run_all.sh bin/shadelab-tests \
	  bin/shadelab-tests-asan:bin/shadelab-asan $(FUZZ_RUNS) script:tests/vectorised_loops.sh \
	  script:tests/flags_stamp.sh

.PHONY: check-flags-stamp
check-flags-stamp:
	@tests/flags_stamp.sh

# Only the optimised run (quick iteration).
test-fast: all bin/shadelab-tests
	@tests/run_all.sh bin/shadelab-tests

# Prints today's vectorised-loop counts in the format of
# tests/vectorised_loops.txt (to update that floor on purpose).
.PHONY: vectorised-loops-table
vectorised-loops-table: deps
	@VEC_COMPILE="$(VEC_COMPILE)" tests/vectorised_loops.sh --table

# Regenerates tests/golden/ from the current build: only on purpose, and
# the commit says why.
goldens: all bin/shadelab-tests
	SHADELAB_UPDATE_GOLDENS=1 bin/shadelab-tests --gtest_filter='Golden.*'

demo: all
	@models/demo.sh

bench: all
	bin/shadelab bench

report: all
	bin/shadelab report

# The yardstick: shadelab bench's ray table traced by Embree (installed on
# demand), one thread. tests/bench/ is not part of lib/ or bin/shadelab.
.PHONY: bench-embree
bench-embree: lib/libshadelab.a
	$(call install_missing,libembree-dev)
	@mkdir -p bin
	$(CXX) -Iinclude -Isrc $(CXXFLAGS) tests/bench/bench_embree.cpp lib/libshadelab.a -lembree3 $(LDLIBS) -o bin/bench-embree
	bin/bench-embree

# The llvmpipe yardstick (issue 11, goal 1): the bench's floor scenes drawn
# by Mesa's llvmpipe through EGL surfaceless (no display) and by shadelab,
# side by side in one process. Installs the GL stack on demand; GL is linked
# into bin/bench-llvmpipe only, never into lib/ or bin/shadelab.
LLVMPIPE_PACKAGES := libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri
.PHONY: bench-llvmpipe
bench-llvmpipe: lib/libshadelab.a
	$(call install_missing,$(LLVMPIPE_PACKAGES))
	@mkdir -p bin
	$(CXX) -Iinclude -Isrc $(CXXFLAGS) tests/bench/bench_llvmpipe.cpp lib/libshadelab.a -lEGL -lOpenGL $(LDLIBS) -o bin/bench-llvmpipe
	@echo "load average before the run: $$(cut -d' ' -f1-3 /proc/loadavg)"
	bin/bench-llvmpipe

clean:
	rm -rf build lib bin

-include $(LIB_OBJ:.o=.d) $(CLI_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(ASAN_OBJ:.o=.d) $(ASAN_CLI_OBJ:.o=.d)
