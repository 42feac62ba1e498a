#include "gl_context.h"

#include <GL/osmesa.h>
#include <GL/gl.h>

#include <cstring>
#include <stdexcept>

namespace gs::render {

namespace {

class OSMesaContextImpl final : public GLContext {
public:
    OSMesaContextImpl(int w, int h) : w_(w), h_(h) {
        if (w <= 0 || h <= 0 || w > 16384 || h > 16384)
            throw std::invalid_argument("offscreen context: size " + std::to_string(w) + "x" +
                                        std::to_string(h) + " outside 1..16384");
        const int attribs[] = {OSMESA_FORMAT,
                               OSMESA_RGBA,
                               OSMESA_DEPTH_BITS,
                               0,
                               OSMESA_STENCIL_BITS,
                               0,
                               OSMESA_ACCUM_BITS,
                               0,
                               OSMESA_PROFILE,
                               OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION,
                               3,
                               OSMESA_CONTEXT_MINOR_VERSION,
                               3,
                               0};
        ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
        if (!ctx_)
            throw std::runtime_error("OSMesaCreateContextAttribs failed (core profile 3.3, RGBA): "
                                     "is Mesa's llvmpipe available (libosmesa6)?");
        buffer_.resize(static_cast<std::size_t>(w) * h * 4);
        makeCurrent();
    }
    ~OSMesaContextImpl() override {
        if (OSMesaGetCurrentContext() == ctx_) OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext(ctx_);
    }
    void makeCurrent() override {
        if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, w_, h_))
            throw std::runtime_error("OSMesaMakeCurrent failed");
        OSMesaPixelStore(OSMESA_Y_UP, 0); // row 0 of buffer_ is the top of the picture
    }
    int width() const override { return w_; }
    int height() const override { return h_; }
    void readback(Image& out) override {
        glFinish();
        out.resize(w_, h_);
        std::memcpy(out.rgba.data(), buffer_.data(), buffer_.size());
    }
    std::string backendName() const override { return "OSMesa"; }

private:
    int w_, h_;
    OSMesaContext ctx_ = nullptr;
    std::vector<std::uint8_t> buffer_;
};

std::string str(GLenum name) {
    const auto* s = reinterpret_cast<const char*>(glGetString(name));
    return s ? s : "";
}

} // namespace

std::unique_ptr<GLContext> createOffscreenContext(int width, int height) {
    return std::make_unique<OSMesaContextImpl>(width, height);
}

std::string GLInfo::summary() const {
    return backend + ": OpenGL " + version + ", " + renderer + ", GLSL " + glsl;
}

GLInfo glInfo(GLContext& ctx) {
    ctx.makeCurrent();
    GLInfo info;
    info.backend = ctx.backendName();
    info.version = str(GL_VERSION);
    info.renderer = str(GL_RENDERER);
    info.vendor = str(GL_VENDOR);
    info.glsl = str(GL_SHADING_LANGUAGE_VERSION);
    if (info.version.empty())
        throw std::runtime_error("glGetString(GL_VERSION) returned NULL: is libGL linked ahead of libOSMesa?");
    return info;
}

GLInfo probeGLInfo() {
    auto ctx = createOffscreenContext(8, 8);
    return glInfo(*ctx);
}

} // namespace gs::render
