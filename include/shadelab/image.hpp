// image.hpp — 8-bit RGB images, output encoding and atomic PNG writing.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace shadelab {

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  // row 0 at the top, 3 bytes a pixel
    uint8_t* at(int x, int y) { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
    const uint8_t* at(int x, int y) const { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
};

// Linear radiance per pixel, row 0 at the top (what render_frame can also
// return beside the encoded image, and what the report compares).
using LinearImage = std::vector<glm::vec3>;

Image make_image(int width, int height, glm::vec3 fill_linear);

// Output encoding of one linear channel: clamp to [0,1], then either
// x*255 rounded to nearest, or the sRGB transfer curve (IEC 61966-2-1)
// first. NaN encodes as 0.
uint8_t encode_channel(float linear, bool srgb);
float srgb_from_linear(float linear);
// The inverse: an sRGB-encoded value in [0, 1] to linear (exact curve).
double linear_from_srgb(double encoded);

// Writes a PNG (src/base/png.hpp): to a temporary file beside `path`,
// then renamed over it, so a failed run never leaves a truncated PNG. The
// output folder is created if missing. Throws InputError naming the file
// when it cannot be written. `threads` compress it (as the `threads`
// setting: 0 = every core); the file is the same bytes for any count.
void write_png(const std::string& path, const Image& image, int threads = 0);

}  // namespace shadelab
