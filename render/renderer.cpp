// The GL renderer. Sections:
//   [shaders]             disks (GL_POINTS, or instanced quads when a disk is too large for a
//                         point) and segments (instanced quads), both antialiased by coverage
//   (the views' CPU side, colours, segments, dots and the legend: views/*.cpp through
//   scene_builder.h; the world -> pixel mapping: mapping.cpp)
//   [Renderer]            the GL objects and the draw
// Colours are computed on the CPU (a few µs per thousand disks); the GPU only rasterises.
#include "renderer.h"

#include "hud.h"
#include "layout.h"
#include "scene_builder.h"

#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gs::render {

namespace {

// ---------------------------------------------------------------- [shaders]

const char* kDiskVs = R"(#version 330 core
layout(location = 0) in vec3 a_disk;   // x, y, r (world)
layout(location = 1) in vec4 a_color;
uniform vec2 u_scale;    // NDC per unit length, x and y
uniform vec2 u_offset;   // NDC of the world origin
uniform vec2 u_viewport; // pixels
uniform int u_points;
out vec4 v_color;
out vec2 v_local;
flat out float v_rpx;
void main() {
    vec2 c = a_disk.xy * u_scale + u_offset;
    float rpx = a_disk.z * u_scale.x * 0.5 * u_viewport.x;
    float ext = rpx + 1.0;               // one pixel for the antialiased edge
    v_color = a_color;
    v_rpx = rpx;
    if (u_points != 0) {
        gl_Position = vec4(c, 0.0, 1.0);
        gl_PointSize = 2.0 * ext;
        v_local = vec2(0.0);
    } else {
        vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
        v_local = corner * ext;
        gl_Position = vec4(c + corner * ext * 2.0 / u_viewport, 0.0, 1.0);
    }
}
)";

const char* kDiskFs = R"(#version 330 core
in vec4 v_color;
in vec2 v_local;
flat in float v_rpx;
uniform int u_points;
out vec4 o_color;
void main() {
    vec2 p = u_points != 0 ? (gl_PointCoord - 0.5) * (2.0 * (v_rpx + 1.0)) : v_local;
    float cover = clamp(v_rpx + 0.5 - length(p), 0.0, 1.0);
    if (cover <= 0.0) discard;
    o_color = vec4(v_color.rgb, v_color.a * cover);
}
)";

const char* kSegVs = R"(#version 330 core
layout(location = 0) in vec4 a_seg;    // x0, y0, x1, y1 (world)
layout(location = 1) in float a_width; // pixels
layout(location = 2) in vec4 a_color;
uniform vec2 u_scale;
uniform vec2 u_offset;
uniform vec2 u_viewport;
uniform float u_aa;      // 1: antialiased edges (lines), 0: hard edges (heat-map cells)
out vec4 v_color;
out vec2 v_local;
flat out vec2 v_halfsize;
void main() {
    vec2 p0 = (a_seg.xy * u_scale + u_offset) * 0.5 * u_viewport; // pixels from the centre
    vec2 p1 = (a_seg.zw * u_scale + u_offset) * 0.5 * u_viewport;
    vec2 d = p1 - p0;
    float len = length(d);
    vec2 t = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-t.y, t.x);
    vec2 halfsize = vec2(0.5 * len, 0.5 * a_width);
    vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
    vec2 local = corner * (halfsize + vec2(u_aa));
    vec2 pos = 0.5 * (p0 + p1) + t * local.x + n * local.y;
    v_color = a_color;
    v_local = local;
    v_halfsize = halfsize;
    gl_Position = vec4(pos * 2.0 / u_viewport, 0.0, 1.0);
}
)";

const char* kSegFs = R"(#version 330 core
in vec4 v_color;
in vec2 v_local;
flat in vec2 v_halfsize;
uniform float u_aa;
out vec4 o_color;
void main() {
    float cover = 1.0;
    if (u_aa > 0.0) {
        vec2 c = clamp(v_halfsize + 0.5 - abs(v_local), 0.0, 1.0);
        cover = c.x * c.y;
        if (cover <= 0.0) discard;
    }
    o_color = vec4(v_color.rgb, v_color.a * cover);
}
)";

GLuint compile(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        glDeleteShader(s);
        throw std::runtime_error(std::string("renderer: shader compile failed: ") + log);
    }
    return s;
}

GLuint link(const char* vs, const char* fs) {
    GLuint v = compile(GL_VERTEX_SHADER, vs);
    GLuint f = compile(GL_FRAGMENT_SHADER, fs);
    GLuint p = glCreateProgram();
    glAttachShader(p, v);
    glAttachShader(p, f);
    glLinkProgram(p);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        glGetProgramInfoLog(p, sizeof log, nullptr, log);
        glDeleteProgram(p);
        throw std::runtime_error(std::string("renderer: program link failed: ") + log);
    }
    return p;
}

} // namespace

// ---------------------------------------------------------------- [Renderer]

struct Renderer::Impl {
    RenderSettings s;
    std::unique_ptr<GLContext> ctx;
    std::unique_ptr<Hud> hud;
    GLuint disk_prog = 0, seg_prog = 0;
    GLuint disk_vao = 0, seg_vao = 0, disk_vbo = 0, seg_vbo = 0;
    std::size_t disk_cap = 0, seg_cap = 0; // in instances
    float max_point = 0;
    Scene scene;
    std::vector<float> scratch;
    Image image;
    Timing timing;
    // A copy of the last scene (before the overlays), for draws with reuse_scene.
    GLuint scene_fbo = 0, scene_rb = 0;
    bool scene_kept = false;
    View scene_view = View::Ke;

    // The scene of a view (no overlays) into the context's framebuffer.
    FrameLayout layout; // of the last draw
    bool layout_held = false; // layout is the first frame's and stays (RenderSettings::hold_layout)
    // The overlays' text scale: the image's (layout.h), 1 in the workbench's fixed columns.
    float hudScale() const { return s.inset_left > 0 || s.inset_right > 0 ? 1.0f : uiMetrics(s.width, s.height).u; }

    void drawScene(const Frame& f, View v) {
        if (!(s.hold_layout && layout_held)) layout = frameLayout(f, s);
        layout_held = true;
        const Mapping m = worldToPixel(f, s, &layout.picture);
        buildScene(f, m, v, scene, scratch, s.range ? &*s.range : nullptr);

        glViewport(0, 0, s.width, s.height);
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_SCISSOR_TEST);
        glDisable(GL_CULL_FACE);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glClearColor(kBackground.r / 255.0f, kBackground.g / 255.0f, kBackground.b / 255.0f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        // Alpha stays 1: written PNGs are opaque even where antialiased edges blend.
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glEnable(GL_PROGRAM_POINT_SIZE);

        drawSegs(scene.rects, m, false);
        drawDisks(scene.disks, m);
        drawSegs(scene.lines, m, true);
        drawDisks(scene.dots, m);
        glBindVertexArray(0);
        glUseProgram(0);
    }

    void keepScene(View v) {
        if (!scene_fbo) {
            glGenRenderbuffers(1, &scene_rb);
            glBindRenderbuffer(GL_RENDERBUFFER, scene_rb);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, s.width, s.height);
            glGenFramebuffers(1, &scene_fbo);
            glBindFramebuffer(GL_FRAMEBUFFER, scene_fbo);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, scene_rb);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
        }
        blit(0, scene_fbo);
        scene_kept = true;
        scene_view = v;
    }
    void blit(GLuint from, GLuint to) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, from);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, to);
        glBlitFramebuffer(0, 0, s.width, s.height, 0, 0, s.width, s.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    void init() {
        ctx = createOffscreenContext(s.width, s.height);
        disk_prog = link(kDiskVs, kDiskFs);
        seg_prog = link(kSegVs, kSegFs);
        GLfloat range[2] = {1, 1};
        glGetFloatv(GL_POINT_SIZE_RANGE, range);
        max_point = range[1];

        glGenVertexArrays(1, &disk_vao);
        glGenBuffers(1, &disk_vbo);
        glBindVertexArray(disk_vao);
        glBindBuffer(GL_ARRAY_BUFFER, disk_vbo);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(DiskInst), reinterpret_cast<void*>(0));
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(DiskInst),
                              reinterpret_cast<void*>(offsetof(DiskInst, rgba)));

        glGenVertexArrays(1, &seg_vao);
        glGenBuffers(1, &seg_vbo);
        glBindVertexArray(seg_vao);
        glBindBuffer(GL_ARRAY_BUFFER, seg_vbo);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(SegInst), reinterpret_cast<void*>(0));
        glVertexAttribDivisor(0, 1);
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, sizeof(SegInst),
                              reinterpret_cast<void*>(offsetof(SegInst, width_px)));
        glVertexAttribDivisor(1, 1);
        glEnableVertexAttribArray(2);
        glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(SegInst),
                              reinterpret_cast<void*>(offsetof(SegInst, rgba)));
        glVertexAttribDivisor(2, 1);
        glBindVertexArray(0);

        if (s.hud || s.legend) hud = std::make_unique<Hud>(s.width, s.height, hudScale());
        image.resize(s.width, s.height);
        const GLenum err = glGetError();
        if (err != GL_NO_ERROR) throw std::runtime_error("renderer: GL error " + std::to_string(err) + " at init");
    }

    void setMapping(GLuint prog, const Mapping& m) {
        const double W = s.width, H = s.height;
        glUniform2f(glGetUniformLocation(prog, "u_scale"), static_cast<float>(2 * m.scale / W),
                    static_cast<float>(2 * m.scale / H));
        glUniform2f(glGetUniformLocation(prog, "u_offset"), static_cast<float>(-1 + 2 * (m.ox - m.scale * m.wx0) / W),
                    static_cast<float>(1 - 2 * (m.oy + m.scale * m.wy1) / H));
        glUniform2f(glGetUniformLocation(prog, "u_viewport"), static_cast<float>(W), static_cast<float>(H));
    }

    template <class T>
    void upload(GLuint vbo, std::size_t& cap, const std::vector<T>& v) {
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        if (v.size() > cap) {
            cap = std::max<std::size_t>(v.size(), 2 * cap);
            glBufferData(GL_ARRAY_BUFFER, cap * sizeof(T), nullptr, GL_STREAM_DRAW);
        }
        glBufferSubData(GL_ARRAY_BUFFER, 0, v.size() * sizeof(T), v.data());
    }

    void drawDisks(const std::vector<DiskInst>& d, const Mapping& m) {
        if (d.empty()) return;
        float rmax = 0;
        for (const DiskInst& k : d) rmax = std::max(rmax, k.r);
        const bool points = 2 * (rmax * m.scale + 1) <= max_point;
        glUseProgram(disk_prog);
        setMapping(disk_prog, m);
        glUniform1i(glGetUniformLocation(disk_prog, "u_points"), points ? 1 : 0);
        glBindVertexArray(disk_vao);
        upload(disk_vbo, disk_cap, d);
        const GLsizei n = static_cast<GLsizei>(d.size());
        if (points) {
            glVertexAttribDivisor(0, 0);
            glVertexAttribDivisor(1, 0);
            glDrawArrays(GL_POINTS, 0, n);
        } else {
            glVertexAttribDivisor(0, 1);
            glVertexAttribDivisor(1, 1);
            glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, n);
        }
    }

    void drawSegs(const std::vector<SegInst>& v, const Mapping& m, bool aa) {
        if (v.empty()) return;
        glUseProgram(seg_prog);
        setMapping(seg_prog, m);
        glUniform1f(glGetUniformLocation(seg_prog, "u_aa"), aa ? 1.0f : 0.0f);
        glBindVertexArray(seg_vao);
        upload(seg_vbo, seg_cap, v);
        glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(v.size()));
    }
};

Renderer::Renderer(RenderSettings s) : impl_(std::make_unique<Impl>()) {
    if (s.width <= 0 || s.height <= 0 || s.width > 16384 || s.height > 16384)
        throw std::invalid_argument("render size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                                    " outside 1..16384");
    impl_->s = s;
    impl_->init();
}

Renderer::~Renderer() {
    if (!impl_ || !impl_->ctx) return;
    impl_->ctx->makeCurrent();
    impl_->hud.reset();
    if (impl_->scene_fbo) {
        glDeleteFramebuffers(1, &impl_->scene_fbo);
        glDeleteRenderbuffers(1, &impl_->scene_rb);
    }
    glDeleteBuffers(1, &impl_->disk_vbo);
    glDeleteBuffers(1, &impl_->seg_vbo);
    glDeleteVertexArrays(1, &impl_->disk_vao);
    glDeleteVertexArrays(1, &impl_->seg_vao);
    glDeleteProgram(impl_->disk_prog);
    glDeleteProgram(impl_->seg_prog);
}

const Image& Renderer::draw(const Frame& f, View v) { return draw(f, v, nullptr, false); }

const Image& Renderer::draw(const Frame& f, View v, UiLayer* ui, bool reuse_scene) {
    using Clock = std::chrono::steady_clock;
    auto ms = [](Clock::time_point a, Clock::time_point b) {
        return std::chrono::duration<double, std::milli>(b - a).count();
    };
    Impl& I = *impl_;
    const auto t0 = Clock::now();
    I.ctx->makeCurrent();
    const bool reuse = reuse_scene && I.scene_kept && I.scene_view == v;
    if (reuse) {
        I.blit(I.scene_fbo, 0);
    } else {
        I.drawScene(f, v);
        if (ui) I.keepScene(v);
    }
    const auto t1 = Clock::now();

    if (ui && !I.hud) I.hud = std::make_unique<Hud>(I.s.width, I.s.height, I.hudScale());
    if (I.hud && (I.s.hud || I.s.legend || ui)) {
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
        I.hud->draw(f, v, I.s.legend ? &I.scene.legend : nullptr, I.layout, ui);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    }
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        throw std::runtime_error("renderer: GL error " + std::to_string(err) + " drawing view " +
                                 std::string(viewName(v)));
    const auto t2 = Clock::now();
    I.ctx->readback(I.image);
    const auto t3 = Clock::now();
    I.timing = {ms(t0, t1), ms(t1, t2), ms(t2, t3)};
    return I.image;
}

const RenderSettings& Renderer::settings() const { return impl_->s; }
void Renderer::setZoom(bool has_zoom, double x0, double y0, double x1, double y1) {
    RenderSettings& s = impl_->s;
    s.has_zoom = has_zoom;
    if (has_zoom) s.zx0 = x0, s.zy0 = y0, s.zx1 = x1, s.zy1 = y1;
    impl_->scene_kept = false;
    impl_->layout_held = false; // laid out anew for the new rectangle
}
PixelRect Renderer::hudRegion() const { return impl_->layout.hud; }
PixelRect Renderer::legendRegion() const { return fitLegend(impl_->scene.legend, impl_->layout); }
const FrameLayout& Renderer::layout() const { return impl_->layout; }
const std::vector<TextBox>& Renderer::lastText() const {
    static const std::vector<TextBox> none;
    return impl_->hud ? impl_->hud->lastText() : none;
}
const Image& Renderer::drawWithoutOverlays(const Frame& f, View v) {
    Impl& I = *impl_;
    I.ctx->makeCurrent();
    I.drawScene(f, v);
    I.scene_kept = false;
    I.ctx->readback(I.image);
    return I.image;
}
GLInfo Renderer::info() { return glInfo(*impl_->ctx); }
Renderer::Timing Renderer::lastTiming() const { return impl_->timing; }

} // namespace gs::render
