// image.cpp — output encoding and atomic PNG writing (stb_image_write).
#include "shadelab/image.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <unistd.h>

#include <stb_image_write.h>

#include "encode.hpp"
#include "shadelab/error.hpp"

namespace shadelab {

Image make_image(int width, int height, glm::vec3 fill_linear) {
    Image img;
    img.width = width;
    img.height = height;
    img.rgb.resize(static_cast<size_t>(width) * height * 3);
    const uint8_t c[3] = {encode_channel(fill_linear.r, false), encode_channel(fill_linear.g, false),
                          encode_channel(fill_linear.b, false)};
    for (size_t i = 0; i < img.rgb.size(); i += 3) std::memcpy(&img.rgb[i], c, 3);
    return img;
}

// sRGB transfer curve (IEC 61966-2-1): linear segment near black, then a
// 1/2.4 power law.
float srgb_from_linear(float x) {
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

const float* srgb_thresholds() {
    static const auto table = [] {
        std::array<float, 255> t{};
        for (int k = 0; k < 255; ++k) {
            // Inverse sRGB curve (IEC 61966-2-1) of (k + 0.5) / 255.
            const double e = (k + 0.5) / 255.0;
            t[k] = static_cast<float>(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
        }
        return t;
    }();
    return table.data();
}

uint8_t encode_channel(float linear, bool srgb) {
    return srgb ? encode_8bit<true>(linear) : encode_8bit<false>(linear);
}

void write_png(const std::string& path, const Image& image) {
    namespace fs = std::filesystem;
    const fs::path out(path);
    std::error_code ec;
    if (out.has_parent_path()) {
        fs::create_directories(out.parent_path(), ec);
        if (ec) throw InputError(path, 0, "cannot create output folder: " + ec.message());
    }
    if (fs::is_directory(out, ec)) throw InputError(path, 0, "output path is a directory");
    // The temporary file sits beside the target so that rename() is atomic.
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    const int ok = stbi_write_png(tmp.c_str(), image.width, image.height, 3, image.rgb.data(),
                                  image.width * 3);
    if (!ok) {
        const int err = errno;
        fs::remove(tmp, ec);
        throw InputError(path, 0, std::string("cannot write PNG") + (err ? ": " + std::string(std::strerror(err)) : ""));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        fs::remove(tmp, ec);
        throw InputError(path, 0, std::string("cannot write PNG: ") + std::strerror(err));
    }
}

}  // namespace shadelab
