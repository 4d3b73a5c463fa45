// encode.hpp — linear radiance to 8-bit output, one channel at a time.
// Clamp to [0,1], then either x*255 rounded to nearest (linear output) or
// the sRGB transfer curve rounded to nearest (--srgb). NaN encodes as 0.
#pragma once
#include <cstdint>

namespace shadelab {

// Byte k+1 starts where the sRGB curve reaches (k + 0.5)/255: the 255
// thresholds are the inverse curve of those points, computed in double.
const float* srgb_thresholds();

template <bool Srgb>
inline uint8_t encode_8bit(float x) {
    if constexpr (Srgb) {
        // Binary search over the thresholds: exact rounding, no pow per pixel.
        const float* t = srgb_thresholds();
        int lo = 0;
        for (int step = 128; step > 0; step >>= 1)
            if (lo + step <= 255 && x >= t[lo + step - 1]) lo += step;
        return static_cast<uint8_t>(lo);  // NaN compares false: 0
    } else {
        const float c = !(x > 0.0f) ? 0.0f : (x < 1.0f ? x : 1.0f);  // NaN -> 0
        return static_cast<uint8_t>(c * 255.0f + 0.5f);
    }
}

}  // namespace shadelab
