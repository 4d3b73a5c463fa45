// fuzz_obj.cpp — libFuzzer target for the OBJ/MTL load path (load_obj).
//
// load_obj reads files, so each input is written to a private temporary
// folder: the bytes before the first NUL become in.obj, the bytes after it
// in.mtl (the seeds name `mtllib in.mtl`; see the Makefile's fuzz block).
// A load must either give a mesh that keeps every invariant the renderer
// relies on (mesh.hpp), with one-line warnings, or throw InputError with a
// one-line message. Anything else aborts, so libFuzzer keeps the input.
#include <sanitizer/common_interface_defs.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/error.hpp"
#include "shadelab/obj_load.hpp"

namespace {

using namespace shadelab;

std::string& dir() {
    static std::string d;
    return d;
}

void remove_dir() {
    std::error_code ec;
    if (!dir().empty()) std::filesystem::remove_all(dir(), ec);
}

[[noreturn]] void broken(const char* what) {
    std::fprintf(stderr, "fuzz_obj: invariant broken: %s\n", what);
    remove_dir();  // abort() skips atexit
    std::abort();
}

void write(const std::string& path, std::string_view bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) broken("cannot write the temporary input");
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool nonnegative(const glm::vec3& v) { return v.x >= 0.0f && v.y >= 0.0f && v.z >= 0.0f; }

// One line, printable: what every warning and error promises (error.hpp).
void check_line(std::string_view s) {
    if (s.empty()) broken("empty message");
    for (const char ch : s)
        if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
            std::fprintf(stderr, "fuzz_obj: message: %s\n", printable(s).c_str());
            broken("message has a control byte");
        }
}

// What a loaded mesh promises the renderer (mesh.hpp) and the MTL checks promise the shader.
void check(const Mesh& m) {
    const size_t nv = m.positions.size();
    if (m.triangles.empty()) broken("a mesh without triangles was returned");
    if (m.normals.size() != nv) broken("normals per vertex");
    if (!m.texcoords.empty() && m.texcoords.size() != nv) broken("texcoords per vertex");
    if (m.material_of.size() != m.triangles.size()) broken("material per triangle");
    if (m.materials.empty()) broken("no materials");
    for (const glm::vec3& p : m.positions)
        if (!finite(p)) broken("non-finite position");
    for (const glm::vec3& n : m.normals)
        if (!finite(n) || std::fabs(glm::length(n) - 1.0f) > 1e-3f) broken("normal not unit");
    for (const glm::vec2& t : m.texcoords)
        if (!std::isfinite(t.x) || !std::isfinite(t.y)) broken("non-finite texcoord");
    for (const glm::uvec3& t : m.triangles)
        if (t.x >= nv || t.y >= nv || t.z >= nv) broken("triangle index out of range");
    for (const uint32_t k : m.material_of)
        if (k >= m.materials.size()) broken("material index out of range");
    for (const Material& mat : m.materials) {
        for (const glm::vec3& c : {mat.ka, mat.kd, mat.ks, mat.ke, mat.tf, mat.kt})
            if (!finite(c) || !nonnegative(c)) broken("material colour");
        if (!std::isfinite(mat.ns) || mat.ns < 0.0f) broken("material Ns");
        if (!std::isfinite(mat.ni) || mat.ni <= 0.0f) broken("material Ni");
        if (!(mat.d >= 0.0f && mat.d <= 1.0f)) broken("material d");
        if (mat.illum < 0 || mat.illum > 10) broken("material illum");
        if (!(mat.aniso >= 0.0f && mat.aniso <= 1.0f)) broken("material aniso");
        if (!std::isfinite(mat.anisor)) broken("material anisor");
    }
}

}  // namespace

// The temporary folder: in /dev/shm where there is one (memory: writing two
// files per input is the target's main cost on a disk), else $TMPDIR or /tmp.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    const char* tmp = std::getenv("TMPDIR");
    for (const std::string& base : {std::string("/dev/shm"), std::string(tmp && *tmp ? tmp : "/tmp")}) {
        std::string templ = base + "/shadelab-fuzz-obj-XXXXXX";
        if (!mkdtemp(templ.data())) continue;
        dir() = templ;
        std::atexit(remove_dir);
        __sanitizer_set_death_callback(remove_dir);  // a sanitizer report ends the run too
        return 0;
    }
    broken("cannot make a temporary folder");
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    const size_t nul = bytes.find('\0');
    const std::string obj = dir() + "/in.obj";
    write(obj, bytes.substr(0, nul));
    write(dir() + "/in.mtl", nul == std::string_view::npos ? std::string_view{} : bytes.substr(nul + 1));
    std::vector<std::string> warnings;
    try {
        ModelPlacement placement;
        placement.fit = (size & 1) != 0;  // both paths: as written, and fitted to the unit sphere
        check(load_obj(obj, placement, &warnings));
    } catch (const InputError& e) {
        check_line(e.what());
        if (!std::string_view(e.what()).starts_with(dir())) broken("error does not name a file");
    }
    for (const std::string& w : warnings) check_line(w);
    return 0;
}
