// report.hpp — the accuracy report: what each step up in accuracy costs.
//
// A knob is one table entry: a name, a scene (built per variant), its
// settings (each a label, a scene variant and scene-file statements), and
// a reference (an image function, or the same scene rendered with other
// statements). run_knob renders every setting, times repeated frames and
// measures the error of the first frame against the reference; the CLI
// (`shadelab report`, src/cli/report_command.cpp) runs accuracy_knobs() and writes
// out/report/accuracy.md, accuracy.png and accuracy.svg (the same plot).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "shadelab/image.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// Error of `image` against `reference` (same size), per channel of the
// linear radiance clamped to [0, 1] (what an 8-bit display can show):
// root-mean-square error, largest absolute error, and PSNR = 20·log10(1/RMSE)
// in dB (+inf when the images are equal). NaN counts as the largest error (1).
struct ErrorStats {
    double rmse = 0, max_abs = 0, psnr = 0;
};
ErrorStats image_error(const LinearImage& image, const LinearImage& reference);

// Least-squares slope of log(y) against log(x) over the pairs with x, y > 0
// (0 when fewer than two such pairs): the convergence rate of an estimator.
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y);

struct KnobSetting {
    std::string label;
    int scene = 0;           // the scene variant (Knob::scene's argument)
    std::string statements;  // scene-file statements applied to it, separated by ';'
    double x = 0;            // the setting's value, for Knob::fit_slope (e.g. samples per point)
    // The plot's line this setting is a point of: the settings of a knob
    // that differ in one quantity (flat shading at 80, 320, ... triangles).
    // Empty: the knob's one line.
    std::string series{};
};

struct Knob {
    std::string name;
    std::string reference;  // what the errors are measured against (named in the table)
    std::function<Scene(int variant)> scene;
    std::vector<KnobSetting> settings;
    // The reference image of a scene variant: reference_image(scene) when
    // set, else the variant rendered with reference_statements.
    std::function<LinearImage(const Scene&)> reference_image;
    std::string reference_statements;
    int reference_scene = 0;  // the variant of the reference; -1: each setting's own variant
    bool fit_slope = false;   // report the log-log slope of RMSE against KnobSetting::x
    std::function<std::string()> extra;  // more markdown after the table (optional)
    // Timed frames per setting at most (0: ReportOptions::max_frames): for
    // knobs whose frames take seconds. Fewer than ReportOptions::min_frames
    // when smaller.
    int max_frames = 0;
    // Non-empty: why the knob cannot run on this machine (a model it needs
    // is absent). run_knob then renders nothing and the table says why.
    std::string unavailable{};
};

struct ReportOptions {
    int min_frames = 7, max_frames = 31;  // timed frames per setting, after one warm-up frame
    double budget_ms = 600;              // stop adding frames past this total (once min_frames are in)
    int threads = 0;                     // 0 = every core
};

struct SettingResult {
    std::string label;
    std::string series;  // KnobSetting::series
    double x = 0;
    int frames = 0;
    TimingSummary ms;
    ErrorStats error;
    double vs_cheapest = 1;  // median time / the knob's smallest median (>= 1)
};

struct KnobResult {
    std::string name, reference;
    double reference_ms = 0;  // time to make one reference image (mean over the variants used)
    int reference_images = 0;
    std::vector<SettingResult> rows;
    bool has_slope = false;
    double slope = 0;
    std::string extra;
    std::string unavailable;  // Knob::unavailable: no rows, the reason instead
};

// Applies scene-file statements (separated by ';') to a scene's settings,
// through the scene parser (errors name `where`).
void apply_statements(Scene& scene, const std::string& statements, const std::string& where);

KnobResult run_knob(const Knob& knob, const ReportOptions& options);

// The knob as a markdown section: heading, reference, table, slope, extra.
std::string knob_markdown(const KnobResult& result);

// Schlick's approximation against the exact Fresnel reflectance for an
// interface of index 1 and n, both ways (into and out of the denser
// medium), over the angles of incidence: a table and the largest error
// over a sweep of every 0.001°.
std::string schlick_error_markdown(double n);

// The eleven knobs of the report (README, "Accuracy and its cost"), with
// images of about `size` x `size` pixels (anti-aliasing and light samples
// at half that, the subsurface models at a quarter).
std::vector<Knob> accuracy_knobs(int size = 256);

// One line of the plot: the rows of knob `knob` with series `name`, in the
// knob's order (its quantity rising, so the line traces the trade-off),
// each (median ms, RMSE). Rows with zero error cannot sit on a log axis and
// are counted in left_out instead; a series with no points is not drawn.
struct PlotSeries {
    size_t knob = 0;
    std::string name;
    std::vector<glm::dvec2> points;
    int left_out = 0;
};
std::vector<PlotSeries> plot_series(const std::vector<KnobResult>& results);

// Error (RMSE, log) against median time per frame (log): one line per
// series, a colour per knob, a dash and marker per series of a knob, tick
// values, axis titles and a legend. The PNG (drawn by the renderer's own
// rasterizer) and the SVG come from one layout (src/report/plot.cpp).
Image error_time_plot(const std::vector<KnobResult>& results, int width, int height);
std::string error_time_svg(const std::vector<KnobResult>& results, int width, int height);

}  // namespace shadelab
