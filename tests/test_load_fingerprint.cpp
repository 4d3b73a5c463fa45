// test_load_fingerprint.cpp — load_obj gives the same bits as the loader
// before the one-pass rewrite (issue 11, goal 6): a 64-bit FNV-1a over every
// output array, the material names, the warnings and the error (if any),
// for the shared models and tinyobjloader's edge files, recorded from the
// old loader. A change to any bit of any of them fails here. Changed on
// purpose since: CornellBox-Original.obj's three, for the warning about its
// `usemtl shortBox` that labels nothing (obj_usemtl.hpp), its only change.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/error.hpp"
#include "shadelab/obj_load.hpp"

namespace shadelab {
namespace {

struct Fnv {
    uint64_t h = 1469598103934665603ull;
    void bytes(const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    }
    template <class T>
    void array(const std::vector<T>& v) {
        const uint64_t n = v.size();
        bytes(&n, sizeof n);
        bytes(v.data(), v.size() * sizeof(T));
    }
    void text(const std::string& s) { array(std::vector<char>(s.begin(), s.end())); }
};

// Everything a load produces (or the error it throws), as one number.
uint64_t fingerprint(const std::string& path, const ModelPlacement& placement, bool with_origin) {
    Fnv f;
    std::vector<std::string> warnings;
    WorldOrigin origin;
    try {
        const Mesh m = load_obj(path, placement, &warnings, with_origin ? &origin : nullptr);
        f.array(m.positions), f.array(m.normals), f.array(m.texcoords), f.array(m.triangles), f.array(m.material_of);
        for (const Material& mat : m.materials) f.text(mat.name);
        const uint64_t textures = m.textures.size();
        f.bytes(&textures, sizeof textures);
        f.bytes(&origin.at, sizeof origin.at);
    } catch (const InputError& e) {
        f.text(std::string("error: ") + e.what());
    }
    for (const std::string& w : warnings) f.text(w);
    return f.h;
}

struct Case {
    const char* file;
    int placement;  // 0: as is, 1: fitted, 2: mirrored, far off, with a world origin
    uint64_t expected;
};

ModelPlacement placement_of(int kind) {
    ModelPlacement p;
    p.fit = kind == 1;
    if (kind == 2)
        p.transform = glm::scale(glm::translate(glm::dmat4(1.0), glm::dvec3(3e6, -2e6, 5e5)), glm::dvec3(-2.0, 0.5, 1.5));
    return p;
}

const Case cases[] = {
#include "load_fingerprints.inc"
};

TEST(LoadFingerprint, SameBitsAsTheOldLoader) {
    const bool print = std::getenv("SHADELAB_PRINT_FINGERPRINTS") != nullptr;
    // The fitted placement (1) centres and scales in double: the sanitizer
    // build contracts that arithmetic into FMAs differently (as it does for
    // the goldens), so its last bits are the optimised build's only there.
#if defined(__SANITIZE_ADDRESS__)
    constexpr bool sanitized = true;
#else
    constexpr bool sanitized = false;
#endif
    for (const Case& c : cases) {
        if (sanitized && c.placement == 1 && !print) continue;
        const uint64_t got = fingerprint(std::string("../shared/models/") + c.file, placement_of(c.placement), c.placement == 2);
        if (print) std::printf("    {\"%s\", %d, 0x%016llxull},\n", c.file, c.placement, static_cast<unsigned long long>(got));
        EXPECT_EQ(got, c.expected) << c.file << " placement " << c.placement;
    }
}

}  // namespace
}  // namespace shadelab
