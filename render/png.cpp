#include "png.h"

#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

// stb_image_write, private to this translation unit (STB_IMAGE_WRITE_STATIC: no clash with the
// copy inside libstb), deflating with zlib at level 1.
namespace {
unsigned char* gsZlibCompress(unsigned char* data, int len, int* out_len, int /*quality*/) {
    uLongf cap = compressBound(static_cast<uLong>(len));
    auto* out = static_cast<unsigned char*>(std::malloc(cap));
    if (!out) return nullptr;
    if (compress2(out, &cap, data, static_cast<uLong>(len), 1) != Z_OK) {
        std::free(out);
        return nullptr;
    }
    *out_len = static_cast<int>(cap);
    return out;
}
} // namespace
#define STBIW_ZLIB_COMPRESS gsZlibCompress
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#include <stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <stb_image.h> // implementation from libstb

namespace gs::render {

namespace {
struct Sink {
    std::FILE* fp = nullptr;
    int err = 0;
};
void sinkWrite(void* ctx, void* data, int size) {
    auto* s = static_cast<Sink*>(ctx);
    if (s->err) return;
    if (std::fwrite(data, 1, static_cast<std::size_t>(size), s->fp) != static_cast<std::size_t>(size))
        s->err = errno ? errno : EIO;
}
} // namespace

void writePng(const std::string& path, const Image& img) {
    if (img.w <= 0 || img.h <= 0 || img.rgba.size() != static_cast<std::size_t>(img.w) * img.h * 4)
        throw std::runtime_error("writePng " + path + ": image is empty or its buffer does not match " +
                                 std::to_string(img.w) + "x" + std::to_string(img.h));
    Sink s;
    s.fp = std::fopen(path.c_str(), "wb");
    if (!s.fp) throw std::runtime_error("cannot write PNG " + path + ": " + std::strerror(errno));
    const int ok = stbi_write_png_to_func(sinkWrite, &s, img.w, img.h, 4, img.rgba.data(), img.w * 4);
    if (std::fflush(s.fp) != 0 && !s.err) s.err = errno ? errno : EIO;
    if (std::fclose(s.fp) != 0 && !s.err) s.err = errno ? errno : EIO;
    if (s.err) {
        std::remove(path.c_str());
        throw std::runtime_error("cannot write PNG " + path + ": " + std::strerror(s.err));
    }
    if (!ok) {
        std::remove(path.c_str());
        throw std::runtime_error("cannot write PNG " + path + ": encoder failed (out of memory?)");
    }
}

Image readPng(const std::string& path) {
    int w = 0, h = 0, n = 0;
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 4);
    if (!data) {
        const char* why = stbi_failure_reason();
        throw std::runtime_error("cannot read PNG " + path + ": " + (why ? why : "unknown error"));
    }
    Image img;
    img.resize(w, h);
    std::memcpy(img.rgba.data(), data, img.rgba.size());
    stbi_image_free(data);
    return img;
}

} // namespace gs::render
