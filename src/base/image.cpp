// image.cpp — output encoding and atomic PNG writing (encoded by base/png.cpp).
#include "shadelab/image.hpp"

#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "base/encode.hpp"
#include "base/png.hpp"
#include "shadelab/error.hpp"
#include "shadelab/threads.hpp"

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

// The inverse sRGB curve (IEC 61966-2-1), exact (in double): what an
// 8-bit threshold below and a texture's sRGB texel decode to.
double linear_from_srgb(double e) { return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4); }

namespace {
std::array<float, 255> make_srgb_thresholds() {
    std::array<float, 255> t{};
    for (int k = 0; k < 255; ++k) t[k] = static_cast<float>(linear_from_srgb((k + 0.5) / 255.0));
    return t;
}
}  // namespace

// Filled before main (no encoding happens during static initialisation).
const std::array<float, 255> srgb_thresholds = make_srgb_thresholds();

uint8_t encode_channel(float linear, bool srgb) {
    return srgb ? encode_8bit<true>(linear) : encode_8bit<false>(linear);
}

namespace {

// Creates a new temporary file in `folder` ("" = the working folder) and
// returns its descriptor, its name in `tmp`, or -1 with errno set. The
// name is short (the target's name may already be near the 255-byte
// limit) and hidden; pid and a counter keep concurrent writers (processes
// or threads) apart. O_EXCL: an existing name, even a planted symlink, is
// never opened, but skipped for the next number.
int create_temp_file(const std::filesystem::path& folder, std::string& tmp) {
    static std::atomic<unsigned> counter{0};
    for (int attempt = 0; attempt < 100; ++attempt) {
        const std::string name = ".shadelab-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".tmp";
        tmp = (folder / name).string();
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0 || errno != EEXIST) return fd;
    }
    errno = EEXIST;
    return -1;
}

// Writes all of `bytes` to the new file `fd`, flushed to the disk, and
// closes it; returns 0 or the errno of the first failure.
int write_whole_file(const int fd, const std::vector<unsigned char>& bytes) {
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int err = n < 0 ? errno : EIO;
            ::close(fd);
            return err;
        }
        done += static_cast<size_t>(n);
    }
    // fsync before rename: otherwise a crash can leave the new name on an
    // empty file on some filesystems, which is the partial PNG this avoids.
    if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {
        const int err = errno;
        ::close(fd);
        return err;
    }
    return ::close(fd) != 0 ? errno : 0;
}

}  // namespace

void write_png(const std::string& path, const Image& image, int threads) {
    namespace fs = std::filesystem;
    const fs::path out(path);
    if (path.empty() || !out.has_filename()) throw InputError(path, 0, "output path names no file");
    if (image.width <= 0 || image.height <= 0 ||
        image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
        throw InputError(path, 0, "cannot write PNG: the image is empty or inconsistent");
    std::error_code ec;
    if (out.has_parent_path()) {
        fs::create_directories(out.parent_path(), ec);
        if (ec) throw InputError(path, 0, "cannot create output folder: " + ec.message());
    }
    if (fs::is_directory(out, ec)) throw InputError(path, 0, "output path is a directory");
    // Encoded in memory first, so that every write below can be checked (a
    // full disk must not give a truncated file and success).
    std::vector<unsigned char> png;
    try {
        png = encode_png(image, resolve_threads(threads));
    } catch (const std::bad_alloc&) {
        throw InputError(path, 0, "cannot encode PNG: out of memory");
    } catch (const std::runtime_error& e) {
        throw InputError(path, 0, std::string("cannot encode PNG: ") + e.what());
    }
    // The temporary file sits in the target's folder so that rename() is atomic.
    std::string tmp;
    const int fd = create_temp_file(out.parent_path(), tmp);
    if (fd < 0) throw InputError(path, 0, std::string("cannot write PNG: ") + std::strerror(errno));
    if (const int err = write_whole_file(fd, png); err != 0) {
        fs::remove(tmp, ec);
        throw InputError(path, 0, std::string("cannot write PNG: ") + std::strerror(err));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        fs::remove(tmp, ec);
        throw InputError(path, 0, std::string("cannot write PNG: ") + std::strerror(err));
    }
}

}  // namespace shadelab
