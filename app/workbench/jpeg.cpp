#include "jpeg.h"

#include <cstdio>
#include <jpeglib.h>

#include <csetjmp>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace gs::workbench {

namespace {
struct ErrorManager {
    jpeg_error_mgr base;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};
extern "C" void onJpegError(j_common_ptr c) {
    auto* e = reinterpret_cast<ErrorManager*>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}
} // namespace

std::string encodeJpeg(const render::Image& img, int quality) {
    jpeg_compress_struct c{};
    ErrorManager err{};
    c.err = jpeg_std_error(&err.base);
    err.base.error_exit = onJpegError;
    unsigned char* out = nullptr;
    unsigned long size = 0;
    if (setjmp(err.jump)) {
        jpeg_destroy_compress(&c);
        std::free(out);
        throw std::runtime_error(std::string("workbench: JPEG encoding failed: ") + err.message);
    }
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, &out, &size);
    c.image_width = static_cast<JDIMENSION>(img.w);
    c.image_height = static_cast<JDIMENSION>(img.h);
#ifdef JCS_EXTENSIONS
    c.input_components = 4;
    c.in_color_space = JCS_EXT_RGBX; // libjpeg-turbo reads RGBA rows as they are
#else
    c.input_components = 3;
    c.in_color_space = JCS_RGB;
#endif
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, quality, TRUE);
    c.dct_method = JDCT_IFAST;
    jpeg_start_compress(&c, TRUE);
#ifndef JCS_EXTENSIONS
    std::vector<unsigned char> row(static_cast<std::size_t>(img.w) * 3);
#endif
    while (c.next_scanline < c.image_height) {
        const unsigned char* src = img.rgba.data() + static_cast<std::size_t>(c.next_scanline) * img.w * 4;
#ifdef JCS_EXTENSIONS
        JSAMPROW r = const_cast<unsigned char*>(src);
#else
        for (int x = 0; x < img.w; ++x)
            for (int k = 0; k < 3; ++k) row[3 * x + k] = src[4 * x + k];
        JSAMPROW r = row.data();
#endif
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    std::string bytes(reinterpret_cast<const char*>(out), size);
    std::free(out);
    return bytes;
}

} // namespace gs::workbench
