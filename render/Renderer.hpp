#pragma once
/// Off-screen OpenGL renderer: Frame -> Image, headless (no display, no GPU needed).
/// One Renderer per thread: each call makes its context current first, so several renderers
/// (even of different backends) may live in one process.
/// Backends: OSMesa (Mesa's software off-screen GL) and EGL surfaceless (llvmpipe or a GPU),
/// chosen at run time. GL 3.3+ core profile; shaders from shaders/, embedded at build time.
/// Discs are instanced impostor quads with an analytic, signed-distance anti-aliased edge;
/// optional 4x MSAA; text through FreeType with DejaVu Sans.

#include "render/Frame.hpp"
#include "render/Image.hpp"

#include <memory>
#include <stdexcept>
#include <string>

namespace grainreel::render {

enum class GlBackend { Auto, OSMesa, Egl };

/// "osmesa" | "egl" | "auto"; throws std::invalid_argument otherwise.
GlBackend parseGlBackend(const std::string& name);
const char* glBackendName(GlBackend backend);

/// No GL context could be made (missing library, no EGL device, ...): names the backend and why.
class GlUnavailable : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct RendererOptions {
    GlBackend backend = GlBackend::Auto;  ///< Auto: OSMesa, then EGL
    int msaaSamples = 0;                  ///< 0 (analytic AA only) or 4 (also 2, 8 where the
                                          ///< driver has them); std::invalid_argument otherwise
    std::string fontPath;                 ///< empty: DejaVu Sans from fonts-dejavu-core
};

class Renderer {
public:
    /// Creates the GL context. Throws GlUnavailable.
    explicit Renderer(const RendererOptions& options = {});
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    GlBackend backend() const;      ///< the backend actually in use
    std::string glVersion() const;  ///< GL_VERSION / GL_RENDERER of the context

    /// Draws the frame and reads it back (any size; the FBO is resized as needed). Throws
    /// std::invalid_argument for a size the driver cannot render, std::runtime_error for a
    /// missing font. A transparent background gives straight (not premultiplied) alpha.
    Image render(const Frame& frame);
    /// The same into `out`, reusing its pixel storage (no allocation when the size is unchanged).
    void render(const Frame& frame, Image& out);

    /// Wall-clock milliseconds of the last render(): drawing (up to glFinish) and readback.
    struct Timings {
        double drawMs = 0.0;
        double readbackMs = 0.0;
    };
    Timings lastTimings() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// Pixel <- world transform used by Renderer for a frame (aspect kept, centred, margins):
/// pixel x to the right, pixel y down from the top-left corner.
struct PixelFromWorld {
    double scale = 1.0;    ///< pixels per world unit
    double offsetX = 0.0;  ///< pixel x of world x = 0
    double offsetY = 0.0;  ///< pixel y of world y = 0
    Point apply(Point w) const { return {offsetX + scale * w.x, offsetY - scale * w.y}; }
};
PixelFromWorld pixelFromWorld(const Frame& frame);

}  // namespace grainreel::render
