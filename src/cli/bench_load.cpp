// bench_load.cpp — print_load_table of bench_load.hpp. The goal it checks
// (issue 11, goal 6): load_obj at most 1.3x the time and 1.5x the peak
// memory of the tinyobjloader parse it starts with.
#define TINYOBJLOADER_USE_DOUBLE
#include <tiny_obj_loader.h>

#include "cli/bench_load.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/stopwatch.hpp"
#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/render.hpp"

namespace shadelab::cli {

namespace {

int64_t max_rss_bytes() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<int64_t>(u.ru_maxrss) * 1024;  // Linux reports KiB
}

// Lowers the high-water mark to what is resident now (Linux >= 4.0: "5" to
// clear_refs), so a child's ru_maxrss does not start at its parent's peak.
// Where that is refused the baseline is the inherited peak and the figure
// can only be too low for a load smaller than that peak.
void reset_high_water() {
    std::ofstream("/proc/self/clear_refs") << "5";
}

// The measuring child: never returns.
[[noreturn]] void run_child(int fd, const std::function<void()>& work) {
    int64_t result = -1;
    try {
        malloc_trim(0);  // the parent's free heap is not the load's
        reset_high_water();
        const int64_t base = max_rss_bytes();
        work();
        result = max_rss_bytes() - base;
    } catch (...) {
        result = -1;
    }
    const ssize_t n = write(fd, &result, sizeof result);
    _exit(n == sizeof result ? 0 : 1);
}

}  // namespace

int64_t child_peak_bytes(const std::function<void()>& work) {
    int fds[2];
    if (pipe(fds) != 0) return -1;
    std::fflush(stdout), std::fflush(stderr);  // the child must not print the parent's buffers again
    const pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        run_child(fds[1], work);
    }
    close(fds[1]);
    int64_t result = -1;
    if (pid < 0 || read(fds[0], &result, sizeof result) != sizeof result) result = -1;
    close(fds[0]);
    int status = 0;
    if (pid > 0 && (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)) result = -1;
    return result;
}

namespace {

// The plain parse a user of tinyobjloader would write: double build,
// untriangulated, MTL files next to the OBJ.
void tinyobj_parse(const std::string& path) {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    const std::string dir = std::filesystem::path(path).parent_path().string() + "/";
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, path.c_str(), dir.c_str(), /*triangulate=*/false))
        throw InputError(path, 0, "tinyobjloader: " + err);
}

// shadelab's load, as load_scene does it for a lone OBJ: fitted, with a world origin.
size_t shadelab_load(const std::string& path) {
    std::vector<std::string> warnings;
    WorldOrigin origin;
    return load_obj(path, ModelPlacement{true, glm::dmat4(1.0)}, &warnings, &origin).triangles.size();
}

// The bench's big model: a UV sphere of about 2M triangles as OBJ text
// (v, vn, f v//vn), written once per run. Empty when it cannot be written.
std::string write_sphere_obj(int64_t triangles) {
    namespace fs = std::filesystem;
    const std::string path =
        (fs::temp_directory_path() / ("shadelab-bench-sphere-" + std::to_string(::getpid()) + ".obj")).string();
    const Mesh m = make_uv_sphere_with_about(triangles);
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return {};
    for (const glm::vec3& p : m.positions) std::fprintf(f, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    for (const glm::vec3& n : m.normals) std::fprintf(f, "vn %.9g %.9g %.9g\n", n.x, n.y, n.z);
    for (const glm::uvec3& t : m.triangles)
        std::fprintf(f, "f %u//%u %u//%u %u//%u\n", t.x + 1, t.x + 1, t.y + 1, t.y + 1, t.z + 1, t.z + 1);
    const bool ok = std::fclose(f) == 0;
    return ok ? path : std::string();
}

struct LoadRow {
    std::string name, path;
};

double median_ms(std::vector<double> v) { return summarize_times(v).median; }

// One row: parse and load alternated `runs` times (medians), then each
// peak once in its own child.
void print_row(const LoadRow& row, int runs) {
    std::vector<double> parse, load;
    size_t tris = 0;
    for (int i = 0; i < runs; ++i) {
        const Stopwatch a;
        tinyobj_parse(row.path);
        parse.push_back(a.ms());
        const Stopwatch b;
        tris = shadelab_load(row.path);
        load.push_back(b.ms());
    }
    const double mb = 1024.0 * 1024.0;
    const double parse_peak = static_cast<double>(child_peak_bytes([&] { tinyobj_parse(row.path); })) / mb;
    const double load_peak = static_cast<double>(child_peak_bytes([&] { shadelab_load(row.path); })) / mb;
    std::error_code ec;
    const double file_mb = static_cast<double>(std::filesystem::file_size(row.path, ec)) / mb;
    const double tp = median_ms(parse), tl = median_ms(load);
    std::printf("%-12s %9zu %8.1f %10.1f %10.1f %9.2fx %10.1f %10.1f %9.2fx\n", row.name.c_str(), tris, file_mb,
                tp, tl, tl / tp, parse_peak, load_peak, load_peak / parse_peak);
    std::fflush(stdout);
}

}  // namespace

void print_load_table(bool quick) {
    std::vector<LoadRow> rows = {{"koala 100k", "../shared/models/koala/koala.obj"},
                                 {"bunny 69k", "../shared/models/bunny/stanford-bunny.obj"}};
    const std::string sphere = quick ? std::string() : write_sphere_obj(2000000);
    if (!sphere.empty()) rows.push_back({"sphere 2M", sphere});
    const int runs = quick ? 3 : 5;
    std::printf("\nshadelab bench: loading an OBJ, tinyobjloader's parse (double, untriangulated) against "
                "load_obj (fitted); medians of %d alternating runs, peaks in a forked child\n", runs);
    std::printf("%-12s %9s %8s %10s %10s %10s %10s %10s %10s\n", "model", "tris", "file MB", "parse ms", "load ms",
                "load/parse", "parse MB", "load MB", "load/parse");
    for (const LoadRow& row : rows) {
        try {
            print_row(row, row.path == sphere ? 3 : runs);
        } catch (const InputError& e) {
            std::fprintf(stderr, "bench: %s (row skipped)\n", e.what());
        }
    }
    std::error_code ec;
    if (!sphere.empty()) std::filesystem::remove(sphere, ec);
}

}  // namespace shadelab::cli
