// An OpenGL context that renders off screen, behind a small interface so that an EGL
// implementation (Mesa dropped OSMesa in 25.1) can be added without touching the views.
// A context is current on one thread at a time (the thread that calls makeCurrent).
#pragma once

#include "image.h"

#include <memory>
#include <string>

namespace gs::render {

class GLContext {
public:
    virtual ~GLContext() = default;
    // Makes the context current on the calling thread, bound to its own colour buffer.
    virtual void makeCurrent() = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;
    // Waits for rendering to finish and copies the colour buffer into `out`, rows top-down
    // (the top row of the picture first), RGBA8. `out` is resized (its storage reused).
    virtual void readback(Image& out) = 0;
    // "OSMesa", later "EGL".
    virtual std::string backendName() const = 0;
};

// An OSMesa context (core profile 3.3 requested; llvmpipe gives 4.5 core here), RGBA, no depth
// buffer, buffer stored top-down (OSMESA_Y_UP = 0). Made current before it is returned.
// Throws std::runtime_error when OSMesa cannot create it or the profile is refused.
std::unique_ptr<GLContext> createOffscreenContext(int width, int height);

struct GLInfo {
    std::string backend, version, renderer, vendor, glsl;
    std::string summary() const; // "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe (...), GLSL 4.50"
};

// The strings of `ctx` (made current).
GLInfo glInfo(GLContext& ctx);
// The strings of a small temporary context (for `--version` and the docs). It leaves no
// context current on the calling thread: call it before creating a renderer on this thread,
// or make the renderer's context current again.
GLInfo probeGLInfo();

} // namespace gs::render
