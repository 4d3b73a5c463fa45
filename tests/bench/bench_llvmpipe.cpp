// bench_llvmpipe.cpp — the yardstick of issue 11's goal 1: Mesa's llvmpipe
// (software OpenGL, LP_NUM_THREADS=2, malloc tuned) and shadelab render the
// bench's floor scenes (src/cli/bench_rig.hpp) side by side in one process,
// in alternating rounds, 1920 x 1080, Blinn-Phong per pixel, 2 point lights.
// A separate program (`make bench-llvmpipe`), never linked into lib/ or
// bin/shadelab: GL comes in through EGL (surfaceless, no display) and GLVND.
//
// The GL side mirrors shadelab's formulas (src/shade/shade.hpp): the same
// world-space Blinn-Phong with inverse-square falloff, the normal
// interpolated perspective-correctly and renormalised per pixel; flat
// shading lights each triangle once at its centroid with its face normal.
// Both write 8-bit linear output clamped to [0, 1].
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "cli/bench_rig.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

constexpr int width = 1920, height = 1080;

// ---- the GL context: EGL surfaceless, desktop GL 3.3 core, an FBO ----------

[[noreturn]] void fail(const std::string& what) {
    std::fprintf(stderr, "bench-llvmpipe: %s\n", what.c_str());
    std::exit(1);
}

// Makes a GL 3.3 core context current with no surface (EGL_KHR_surfaceless_context).
void make_gl_context() {
    EGLDisplay dpy = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor))
        fail("no EGL surfaceless display (Mesa's libegl-mesa0 and libgl1-mesa-dri installed?)");
    if (!eglBindAPI(EGL_OPENGL_API)) fail("EGL cannot bind desktop OpenGL");
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (ctx == EGL_NO_CONTEXT) fail("EGL could not create a GL 3.3 core context");
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) fail("EGL could not make the context current");
}

// The render target: RGBA8 colour and 24-bit depth renderbuffers.
void make_framebuffer() {
    GLuint fbo = 0, rb[2] = {0, 0};
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(2, rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("framebuffer incomplete");
    glViewport(0, 0, width, height);
    const glm::vec3 bg = cli::bench_background;
    glClearColor(bg.r, bg.g, bg.b, 1.0f);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glFrontFace(GL_CCW);  // counter-clockwise = front, as in shadelab's Mesh
    glCullFace(GL_BACK);
}

// ---- the shaders --------------------------------------------------------------

// shade.hpp's kernel for 2 point lights, Blinn-Phong, not normalised:
// L = Ka·La + Σ I/r² · (Kd·max(0, N·L) + Ks·[N·L > 0]·max(0, N·H)^Ns).
const char* const blinn_phong_glsl = R"(
uniform vec3 eye, ambient, ka, kd, ks;
uniform vec3 light_pos[2], light_int[2];
uniform float ns;
vec3 blinn_phong(vec3 p, vec3 n) {
    vec3 c = ka * ambient;
    vec3 v = normalize(eye - p);
    for (int i = 0; i < 2; ++i) {
        vec3 d = light_pos[i] - p;
        float r2 = dot(d, d);
        vec3 l = d * inversesqrt(r2);
        float n_dot_l = dot(n, l);
        vec3 h = l + v;
        float h2 = dot(h, h);
        float n_dot_h = h2 > 1e-30 ? dot(n, h) * inversesqrt(h2) : 0.0;
        float spec = n_dot_l > 0.0 ? pow(max(n_dot_h, 0.0), ns) : 0.0;
        c += light_int[i] / r2 * (kd * max(n_dot_l, 0.0) + ks * spec);
    }
    return c;
}
)";

const char* const phong_vs = R"(
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 clip_from_world;
out vec3 world_pos, world_normal;
void main() {
    world_pos = position;
    world_normal = normal;
    gl_Position = clip_from_world * vec4(position, 1.0);
}
)";

const char* const phong_fs = R"(
in vec3 world_pos, world_normal;
out vec4 colour;
void main() {
    float n2 = dot(world_normal, world_normal);
    vec3 n = n2 > 1e-30 ? world_normal * inversesqrt(n2) : vec3(0.0);
    colour = vec4(blinn_phong(world_pos, n), 1.0);
}
)";

// Flat: every corner carries its triangle's centroid and face normal, so
// the provoking vertex lights the centroid, as shadelab's flat pre-pass does.
const char* const flat_vs = R"(
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 face_centre;
layout(location = 2) in vec3 face_normal;
uniform mat4 clip_from_world;
flat out vec3 lit;
void main() {
    lit = blinn_phong(face_centre, face_normal);
    gl_Position = clip_from_world * vec4(position, 1.0);
}
)";

const char* const flat_fs = R"(
flat in vec3 lit;
out vec4 colour;
void main() { colour = vec4(lit, 1.0); }
)";

GLuint compile(GLenum kind, const std::vector<const char*>& parts) {
    std::vector<const char*> src = {"#version 330 core\n"};
    src.insert(src.end(), parts.begin(), parts.end());
    const GLuint sh = glCreateShader(kind);
    glShaderSource(sh, static_cast<GLsizei>(src.size()), src.data(), nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = "";
        glGetShaderInfoLog(sh, sizeof log, nullptr, log);
        fail(std::string("shader does not compile: ") + log);
    }
    return sh;
}

GLuint link_program(bool flat) {
    const GLuint vs = flat ? compile(GL_VERTEX_SHADER, {blinn_phong_glsl, flat_vs})
                           : compile(GL_VERTEX_SHADER, {phong_vs});
    const GLuint fs = flat ? compile(GL_FRAGMENT_SHADER, {flat_fs})
                           : compile(GL_FRAGMENT_SHADER, {blinn_phong_glsl, phong_fs});
    const GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) fail("shader program does not link");
    return prog;
}

// The scene's camera, material and first two lights as the program's uniforms.
void set_uniforms(GLuint prog, const Scene& scene) {
    const RenderSettings& s = scene.settings;
    const Camera& c = s.camera;
    const glm::dmat4 m = glm::perspective(glm::radians(c.fov_deg), double(s.width) / s.height, c.near, c.far) *
                         glm::lookAt(c.eye, c.target, c.up);
    const glm::mat4 clip_from_world(m);
    const Material& mat = scene.mesh.materials[0];
    glUseProgram(prog);
    glUniformMatrix4fv(glGetUniformLocation(prog, "clip_from_world"), 1, GL_FALSE, glm::value_ptr(clip_from_world));
    const glm::vec3 eye(c.eye);
    glUniform3fv(glGetUniformLocation(prog, "eye"), 1, glm::value_ptr(eye));
    glUniform3fv(glGetUniformLocation(prog, "ambient"), 1, glm::value_ptr(s.ambient));
    glUniform3fv(glGetUniformLocation(prog, "ka"), 1, glm::value_ptr(mat.ka));
    glUniform3fv(glGetUniformLocation(prog, "kd"), 1, glm::value_ptr(mat.kd));
    glUniform3fv(glGetUniformLocation(prog, "ks"), 1, glm::value_ptr(mat.ks));
    glUniform1f(glGetUniformLocation(prog, "ns"), mat.ns);
    glm::vec3 pos[2], inten[2];
    for (int i = 0; i < 2; ++i) pos[i] = s.point_lights[i].position, inten[i] = s.point_lights[i].intensity;
    glUniform3fv(glGetUniformLocation(prog, "light_pos"), 2, glm::value_ptr(pos[0]));
    glUniform3fv(glGetUniformLocation(prog, "light_int"), 2, glm::value_ptr(inten[0]));
}

// ---- the meshes, uploaded once ---------------------------------------------------

struct GlDraw {
    GLuint vao = 0, buffers[2] = {0, 0};
    GLsizei count = 0;  // indices (Phong) or corners (flat)
    bool indexed = true;
};

// Float attributes, `floats` per vertex, at locations 0, 1, ... 3 floats each.
void upload_vertices(GLuint vbo, const std::vector<float>& data, int attributes) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
    const GLsizei stride = static_cast<GLsizei>(attributes * 3 * sizeof(float));
    for (int a = 0; a < attributes; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(a * 3 * sizeof(float)));
    }
}

// Phong: shared vertices (position, normal) and the index buffer.
GlDraw upload_indexed(const Mesh& mesh) {
    GlDraw d;
    glGenVertexArrays(1, &d.vao);
    glBindVertexArray(d.vao);
    glGenBuffers(2, d.buffers);
    std::vector<float> v;
    v.reserve(mesh.positions.size() * 6);
    for (size_t i = 0; i < mesh.positions.size(); ++i)
        for (const glm::vec3& a : {mesh.positions[i], mesh.normals[i]}) v.insert(v.end(), {a.x, a.y, a.z});
    upload_vertices(d.buffers[0], v, 2);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, d.buffers[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.triangles.size() * sizeof(glm::uvec3)),
                 mesh.triangles.data(), GL_STATIC_DRAW);
    d.count = static_cast<GLsizei>(mesh.triangles.size() * 3);
    return d;
}

// Flat: three corners per triangle, each with the centroid and face normal.
GlDraw upload_flat(const Mesh& mesh) {
    GlDraw d;
    d.indexed = false;
    glGenVertexArrays(1, &d.vao);
    glBindVertexArray(d.vao);
    glGenBuffers(1, d.buffers);
    std::vector<float> v;
    v.reserve(mesh.triangles.size() * 27);
    for (const glm::uvec3& t : mesh.triangles) {
        const glm::vec3 p[3] = {mesh.positions[t.x], mesh.positions[t.y], mesh.positions[t.z]};
        const glm::vec3 centroid = (p[0] + p[1] + p[2]) / 3.0f, n = unit_face_normal(p[0], p[1], p[2]);
        for (const glm::vec3& corner : p)
            for (const glm::vec3& a : {corner, centroid, n}) v.insert(v.end(), {a.x, a.y, a.z});
    }
    upload_vertices(d.buffers[0], v, 3);
    d.count = static_cast<GLsizei>(mesh.triangles.size() * 3);
    return d;
}

void release(GlDraw& d) {
    glDeleteBuffers(d.indexed ? 2 : 1, d.buffers);
    glDeleteVertexArrays(1, &d.vao);
}

// One llvmpipe frame, as an application would draw it: clear, draw, and
// wait for the rasterizer threads to finish (glFinish).
void gl_frame(const GlDraw& d) {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (d.indexed) glDrawElements(GL_TRIANGLES, d.count, GL_UNSIGNED_INT, nullptr);
    else glDrawArrays(GL_TRIANGLES, 0, d.count);
    glFinish();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// CPU time of the whole process (all threads) in ms: a second view of the
// work each renderer does, which waiting for a busy machine's cores does not
// inflate (sharing its caches and memory still does).
double process_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// ---- the two images, compared -------------------------------------------------------

struct Agreement {
    double covered_shadelab = 0, covered_gl = 0;  // fraction of the image
    double mean_levels = 0;                       // mean |difference| per channel, 8-bit levels
    double far_share = 0;                         // pixels with a channel more than 8 levels apart
    double differ_share = 0;                      // pixels not bit-identical
};

// --images DIR: both pictures of each scene as PNGs, to look at.
std::string image_dir;
int images_written = 0;

void write_gl_image(const std::vector<uint8_t>& rgba, const std::string& path) {
    Image img;
    img.width = width, img.height = height;
    img.rgb.resize(static_cast<size_t>(width) * height * 3);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = rgba[(static_cast<size_t>(height - 1 - y) * width + x) * 4 + c];
    write_png(path, img);
}

// llvmpipe's pixels (read back once, bottom row first) against shadelab's
// image; coverage from llvmpipe's depth buffer and shadelab's pixel count.
Agreement compare_images(const Image& img, const RenderStats& st) {
    std::vector<uint8_t> rgba(static_cast<size_t>(width) * height * 4);
    std::vector<float> depth(static_cast<size_t>(width) * height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    Agreement a;
    double sum = 0;
    size_t covered = 0, far = 0, differ = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const size_t g = static_cast<size_t>(height - 1 - y) * width + x;
            covered += depth[g] < 1.0f;
            int worst = 0;
            for (int c = 0; c < 3; ++c) {
                const int diff = std::abs(int(rgba[g * 4 + c]) - int(img.at(x, y)[c]));
                sum += diff, worst = std::max(worst, diff);
            }
            far += worst > 8;
            differ += worst > 0;
        }
    const double pixels = double(width) * height;
    a.covered_gl = covered / pixels, a.covered_shadelab = st.pixels_covered / pixels;
    a.mean_levels = sum / (3 * pixels), a.far_share = far / pixels;
    a.differ_share = differ / pixels;
    if (!image_dir.empty()) write_gl_image(rgba, image_dir + "/" + std::to_string(++images_written) + "-llvmpipe.png"),
        write_png(image_dir + "/" + std::to_string(images_written) + "-shadelab.png", img);
    return a;
}

// ---- one scene, both renderers in alternating rounds ------------------------------------

struct Result {
    double shadelab_ms, gl_ms;
    double shadelab_cpu_ms, gl_cpu_ms;  // CPU time per frame, all threads
    int frames;  // per renderer
    Agreement agree;
};

// Rounds of `per_round` frames each, shadelab first, until each side has
// at least min_frames and shadelab's frames took `budget_ms`, or max_rounds.
Result measure(const Scene& scene, const GlDraw& d, int per_round, int min_frames, double budget_ms, int max_rounds) {
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    for (int i = 0; i < 2; ++i) render_frame(scene, plan, *ctx), gl_frame(d);  // warm-up: buffers, caches, JIT
    std::vector<double> ours, theirs, our_cpu, their_cpu;
    double total = 0;
    for (int round = 0; round < max_rounds && (int(ours.size()) < min_frames || total < budget_ms); ++round) {
        for (int i = 0; i < per_round; ++i) {
            RenderStats st;
            const double c0 = process_cpu_ms();
            render_frame(scene, plan, *ctx, &st);
            our_cpu.push_back(process_cpu_ms() - c0);
            ours.push_back(st.times.frame);
            total += st.times.frame;
        }
        for (int i = 0; i < per_round; ++i) {
            const auto t0 = Clock::now();
            const double c0 = process_cpu_ms();
            gl_frame(d);
            their_cpu.push_back(process_cpu_ms() - c0);
            theirs.push_back(ms_since(t0));
        }
    }
    RenderStats st;
    const Image& img = render_frame(scene, plan, *ctx, &st);
    return {median(ours), median(theirs), median(our_cpu), median(their_cpu), int(ours.size()), compare_images(img, st)};
}

// Shared by consecutive rows (the two 2M rows): built once.
struct CurrentMesh {
    std::string name;
    Mesh mesh;
};

// Returns llvmpipe's median ms (for the floor line printed at the end).
double run_scene(const cli::FloorScene& f, CurrentMesh& current, GLuint phong, GLuint flat) {
    if (f.name != current.name) current = {f.name, f.mesh()};
    const Scene scene = cli::bench_scene(current.mesh, width, height, f.shading, 2, f.cull, 2);
    // What the shaders hard-code (tests/test_bench_rig.cpp pins it too).
    if (scene.settings.point_lights.size() != 2 || scene.mesh.materials.size() != 1)
        fail("the rig changed: the shaders expect 2 point lights and 1 material");
    const bool is_flat = f.shading == Shading::flat;
    GlDraw d = is_flat ? upload_flat(scene.mesh) : upload_indexed(scene.mesh);
    set_uniforms(is_flat ? flat : phong, scene);
    if (f.cull) glEnable(GL_CULL_FACE);
    else glDisable(GL_CULL_FACE);
    const bool big = scene.mesh.triangles.size() > 400000;
    const Result r = measure(scene, d, 3, big ? 9 : 15, big ? 600 : 300, big ? 3 : 10);
    release(d);
    const std::string label = f.name + (is_flat ? ", flat" : "") + (f.cull ? ", culled" : "");
    std::printf("| %-26s | %9zu | %11.2f | %11.2f | %8.2fx | %8.2fx | %6d | %6.2f%% | %6.2f%% | %6.3f | %6.3f%% | %6.3f%% |\n",
                label.c_str(), scene.mesh.triangles.size(), r.shadelab_ms, r.gl_ms, r.gl_ms / r.shadelab_ms,
                r.gl_cpu_ms / r.shadelab_cpu_ms, r.frames,
                100 * r.agree.covered_shadelab, 100 * r.agree.covered_gl, r.agree.mean_levels,
                100 * r.agree.differ_share, 100 * r.agree.far_share);
    std::fflush(stdout);
    return r.gl_ms;
}

// glibc's malloc returns blocks over 128 KiB to the system at free() and
// trims the heap top: llvmpipe allocates its per-draw vertex and bin
// buffers anew each frame, so every frame would page-fault them in again.
// No mmap (blocks come from the heap and are reused) and no trimming keeps
// them mapped. Same as GLIBC_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=...
void tune_malloc() {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace

// The 1, 5 and 15 minute load averages, as /proc/loadavg gives them.
std::string load_average() {
    char buf[64] = "";
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
        if (!std::fgets(buf, sizeof buf, f)) buf[0] = 0;
        std::fclose(f);
    }
    std::string s(buf);
    for (int i = 0, n = 0; i < int(s.size()); ++i)
        if (s[i] == ' ' && ++n == 3) return s.substr(0, i);
    return s;
}

// Options: --no-malloc-tuning (to see what the tuning buys), --images DIR.
int main(int argc, char** argv) {
    bool tuned = true;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--no-malloc-tuning") == 0) tuned = false;
        else if (std::strcmp(argv[i], "--images") == 0 && i + 1 < argc) image_dir = argv[++i];
        else fail(std::string("unknown argument ") + argv[i] + " (--no-malloc-tuning, --images DIR)");
    }
    if (tuned) tune_malloc();
    // Before the driver loads: llvmpipe, 2 rasterizer threads, on any machine.
    setenv("LP_NUM_THREADS", "2", 1);
    setenv("LIBGL_ALWAYS_SOFTWARE", "1", 1);
    setenv("GALLIUM_DRIVER", "llvmpipe", 1);
    make_gl_context();
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    std::printf("llvmpipe yardstick: GL_RENDERER %s, GL_VERSION %s\n", renderer,
                reinterpret_cast<const char*>(glGetString(GL_VERSION)));
    if (!renderer || !std::strstr(renderer, "llvmpipe")) fail("the GL driver is not llvmpipe");
    std::printf("LP_NUM_THREADS=2, malloc %s; shadelab 2 threads; %dx%d, Blinn-Phong, 2 point lights;"
                " medians of alternating rounds of 3 frames each\n\n",
                tuned ? "tuned (M_MMAP_MAX 0, M_TRIM_THRESHOLD 1 GiB, M_TOP_PAD 64 MiB)" : "untuned", width, height);
    make_framebuffer();
    const GLuint phong = link_program(false), flat = link_program(true);
    Mesh bunny;
    const cli::MeshMaker bun = [&bunny] { return bunny; };
    const cli::MeshMaker* have_bunny = cli::load_bench_bunny(bunny) ? &bun : nullptr;
    std::printf("| %-26s | %9s | %11s | %11s | %9s | %9s | %6s | %7s | %7s | %6s | %7s | %7s |\n", "scene",
                "triangles", "shadelab ms", "llvmpipe ms", "faster by", "CPU ratio", "frames", "covered", "llvmpipe",
                "levels", "differ", "far px");
    std::printf("|%s|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n", std::string(28, '-').c_str());
    CurrentMesh current;
    std::string floor_line;
    for (const cli::FloorScene& f : cli::floor_scenes(have_bunny)) {
        char ms[32];
        std::snprintf(ms, sizeof ms, "%s%.4g", floor_line.empty() ? "" : ", ", run_scene(f, current, phong, flat));
        floor_line += ms;
    }
    std::printf("\nms: wall-time medians (shadelab: render_frame's frame time, as shadelab bench prints it; llvmpipe:\n"
                "glClear + draw + glFinish); faster by = llvmpipe ms / shadelab ms; CPU ratio: the same for the\n"
                "process CPU time per frame (all threads), which waiting for busy cores does not inflate;\n"
                "covered: shadelab's covered pixels, llvmpipe: its depth-tested pixels (fractions of the image);\n"
                "levels: mean |difference| per channel in 8-bit levels; differ: pixels not bit-identical;\n"
                "far px: pixels with a channel more than 8 levels apart\n");
    // Ready to paste into src/cli/bench.cpp when measured on a quiet machine.
    std::printf("\nsrc/cli/bench.cpp floor (load average now %s):\nconstexpr double llvmpipe_floor_ms[] = {%s};\n",
                load_average().c_str(), floor_line.c_str());
    return 0;
}
