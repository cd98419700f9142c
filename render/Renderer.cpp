// Renderer: Frame -> Image through an off-screen GL 3.3 core context (render/GlContext.hpp).
//
// Conventions:
//   - Pixel space is the image's: x right, y down from the top-left corner, pixel centres at
//     +0.5. The projection is flipped vertically (pixel y = 0 goes to GL window row 0), so
//     glReadPixels, which returns the bottom window row first, returns the image's top row
//     first: the readback is one straight copy into Image::pixels, no row flip. The fragment
//     shaders use gl_FragCoord.xy as the pixel position directly.
//   - Colours are blended premultiplied (GL_ONE, GL_ONE_MINUS_SRC_ALPHA); the shaders take
//     straight RGBA and premultiply. With an opaque background the image stays fully opaque;
//     with a transparent one the readback is un-premultiplied.
//   - One instance buffer upload and one instanced draw per kind (discs, segments + polylines,
//     glyphs) per frame; glFinish only before the readback.

#include "render/Renderer.hpp"

#include "render/EmbeddedShaders.hpp"
#include "render/GlContext.hpp"
#include "render/Utf8.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <unordered_map>
#include <vector>

namespace grainreel::render {

PixelFromWorld pixelFromWorld(const Frame& frame) {
    const double viewWidth = frame.view.right - frame.view.left;
    const double viewHeight = frame.view.top - frame.view.bottom;
    const double availableX = std::max(1.0, double(frame.width) - 2.0 * frame.margin);
    const double availableY = std::max(1.0, double(frame.height) - 2.0 * frame.margin);
    double scale = 1.0;
    if (viewWidth > 0.0 && viewHeight > 0.0)
        scale = std::min(availableX / viewWidth, availableY / viewHeight);
    else if (viewWidth > 0.0)
        scale = availableX / viewWidth;
    else if (viewHeight > 0.0)
        scale = availableY / viewHeight;
    // The view, scaled, is centred in the area inside the margins.
    const double left = 0.5 * (double(frame.width) - scale * std::max(viewWidth, 0.0));
    const double top = 0.5 * (double(frame.height) - scale * std::max(viewHeight, 0.0));
    PixelFromWorld t;
    t.scale = scale;
    t.offsetX = left - scale * frame.view.left;
    t.offsetY = top + scale * frame.view.top;
    return t;
}

namespace {

// ------------------------------------------------------------------- instance layouts

struct DiscInstance {
    float x, y, radius, outlineWidth;  // pixels
    Rgba fill, outline;
};
static_assert(sizeof(DiscInstance) == 24);

struct SegmentInstance {
    float fromX, fromY, toX, toY;                  // pixels
    float halfWidth, headLength, headHalf, flags;  // pixels; flags: 1 round caps, 2 arrow
    Rgba colour;
};
static_assert(sizeof(SegmentInstance) == 36);

struct GlyphInstance {
    float left, top, right, bottom;              // pixels
    float texLeft, texTop, texRight, texBottom;  // atlas texels
    Rgba colour;
};
static_assert(sizeof(GlyphInstance) == 36);

constexpr float kRoundCapsFlag = 1.0f;
constexpr float kArrowFlag = 2.0f;

bool isFinite(Point p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// ------------------------------------------------------------------------------ UTF-8

// ------------------------------------------------------------------------- glyph atlas

/// FreeType glyphs rasterised on demand into one grey atlas (CPU copy, uploaded when changed),
/// cached per (pixel size, code point); rows are packed in shelves and the atlas grows down.
class GlyphAtlas {
public:
    struct Glyph {
        int x = 0, y = 0, width = 0, height = 0;  // in the atlas
        int left = 0, top = 0;                    // bitmap offset from the pen, pixels (y up)
        long advance = 0;                         // 26.6 pixels
        FT_UInt index = 0;
    };
    struct Metrics {
        long ascender = 0, descender = 0, lineHeight = 0;  // 26.6 pixels; descender < 0
        bool kerning = false;
    };

    explicit GlyphAtlas(const std::string& fontPath) : m_path(fontPath) {
        if (FT_Init_FreeType(&m_library) != 0) throw std::runtime_error("FreeType: FT_Init_FreeType failed");
        const FT_Error e = FT_New_Face(m_library, fontPath.c_str(), 0, &m_face);
        if (e != 0) {
            FT_Done_FreeType(m_library);
            std::ostringstream os;
            os << "font '" << fontPath << "': FreeType could not open it (error " << e
               << (e == FT_Err_Cannot_Open_Resource  ? ", cannot open the file"
                   : e == FT_Err_Unknown_File_Format ? ", not a font"
                                                     : "")
               << "); install fonts-dejavu-core or set RendererOptions::fontPath";
            throw std::runtime_error(os.str());
        }
        m_pixels.assign(std::size_t(kWidth) * m_height, 0);
    }
    ~GlyphAtlas() {
        FT_Done_Face(m_face);
        FT_Done_FreeType(m_library);
    }
    GlyphAtlas(const GlyphAtlas&) = delete;
    GlyphAtlas& operator=(const GlyphAtlas&) = delete;

    static int pixelSize(double size) {
        if (!std::isfinite(size)) return 14;
        return int(std::clamp(std::lround(size), 1L, 1024L));
    }

    const Metrics& metrics(int px) {
        auto it = m_metrics.find(px);
        if (it != m_metrics.end()) return it->second;
        select(px);
        Metrics m;
        m.ascender = m_face->size->metrics.ascender;
        m.descender = m_face->size->metrics.descender;
        m.lineHeight = m_face->size->metrics.height;
        m.kerning = FT_HAS_KERNING(m_face);
        return m_metrics.emplace(px, m).first->second;
    }

    long kerning(int px, FT_UInt left, FT_UInt right) {
        if (!metrics(px).kerning || left == 0 || right == 0) return 0;
        select(px);
        FT_Vector delta{0, 0};
        if (FT_Get_Kerning(m_face, left, right, FT_KERNING_DEFAULT, &delta) != 0) return 0;
        return delta.x;
    }

    const Glyph& glyph(int px, char32_t cp) {
        const std::uint64_t key = (std::uint64_t(px) << 32) | cp;
        auto it = m_glyphs.find(key);
        if (it != m_glyphs.end()) return it->second;
        select(px);
        Glyph g;
        g.index = FT_Get_Char_Index(m_face, cp);  // 0: the font's "missing" glyph
        if (FT_Load_Glyph(m_face, g.index, FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT) == 0) {
            const FT_GlyphSlot slot = m_face->glyph;
            const FT_Bitmap& bm = slot->bitmap;
            g.advance = slot->advance.x;
            g.left = slot->bitmap_left;
            g.top = slot->bitmap_top;
            if (bm.pixel_mode == FT_PIXEL_MODE_GRAY && bm.width > 0 && bm.rows > 0 &&
                place(int(bm.width), int(bm.rows), g)) {
                for (int row = 0; row < g.height; ++row) {
                    const unsigned char* src = bm.buffer + std::ptrdiff_t(row) * bm.pitch;
                    std::memcpy(&m_pixels[std::size_t(g.y + row) * kWidth + g.x], src, std::size_t(g.width));
                }
                m_dirtyTop = std::min(m_dirtyTop, g.y);
                m_dirtyBottom = std::max(m_dirtyBottom, g.y + g.height);
            }
        }
        return m_glyphs.emplace(key, g).first->second;
    }

    static constexpr int kWidth = 1024;
    int height() const { return m_height; }
    const std::uint8_t* pixels() const { return m_pixels.data(); }
    /// Rows [top, bottom) changed since the last markClean(); top >= bottom: none.
    int dirtyTop() const { return m_dirtyTop; }
    int dirtyBottom() const { return m_dirtyBottom; }
    void markClean() {
        m_dirtyTop = m_height;
        m_dirtyBottom = 0;
    }

private:
    void select(int px) {
        if (px == m_selected) return;
        if (FT_Set_Pixel_Sizes(m_face, 0, FT_UInt(px)) != 0)
            throw std::runtime_error("font '" + m_path + "': cannot set size " + std::to_string(px) + " px");
        m_selected = px;
    }

    bool place(int w, int h, Glyph& g) {
        constexpr int pad = 1;
        if (w + 2 * pad > kWidth) return false;
        if (m_shelfX + w + pad > kWidth) {
            m_shelfY += m_shelfHeight + pad;
            m_shelfX = pad;
            m_shelfHeight = 0;
        }
        while (m_shelfY + h + pad > m_height) {
            if (m_height >= kMaxHeight) return false;
            m_height *= 2;
            m_pixels.resize(std::size_t(kWidth) * m_height, 0);
            m_dirtyTop = 0;
            m_dirtyBottom = m_height;
        }
        g.x = m_shelfX;
        g.y = m_shelfY;
        g.width = w;
        g.height = h;
        m_shelfX += w + pad;
        m_shelfHeight = std::max(m_shelfHeight, h);
        return true;
    }

    static constexpr int kMaxHeight = 8192;
    std::string m_path;
    FT_Library m_library = nullptr;
    FT_Face m_face = nullptr;
    int m_selected = 0;
    std::vector<std::uint8_t> m_pixels;
    int m_height = 256;
    int m_shelfX = 1, m_shelfY = 1, m_shelfHeight = 0;
    int m_dirtyTop = 0, m_dirtyBottom = 256;  // all of it, for the first upload
    std::unordered_map<std::uint64_t, Glyph> m_glyphs;
    std::unordered_map<int, Metrics> m_metrics;
};

// --------------------------------------------------------------------------- GL helpers

/// The info log of a shader or program (GetShaderiv/GetShaderInfoLog or the Program pair).
template <class GetIv, class GetLog>
std::string infoLog(GetIv getIv, GetLog getLog, GLuint object) {
    GLint length = 0;
    getIv(object, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    getLog(object, GLsizei(log.size()), nullptr, log.data());
    return log.c_str();  // up to the terminating zero
}

GLuint compileShader(const GlFunctions& gl, GLenum type, const char* source, const char* name) {
    const GLuint shader = gl.CreateShader(type);
    gl.ShaderSource(shader, 1, &source, nullptr);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(gl.GetShaderiv, gl.GetShaderInfoLog, shader);
        gl.DeleteShader(shader);
        throw std::runtime_error(std::string("shader ") + name + " does not compile: " + log);
    }
    return shader;
}

GLuint linkProgram(const GlFunctions& gl, const char* vertex, const char* fragment, const char* name) {
    const std::string base(name);
    const GLuint vs = compileShader(gl, GL_VERTEX_SHADER, vertex, (base + ".vert").c_str());
    GLuint fs = 0;
    try {
        fs = compileShader(gl, GL_FRAGMENT_SHADER, fragment, (base + ".frag").c_str());
    } catch (...) {
        gl.DeleteShader(vs);
        throw;
    }
    const GLuint program = gl.CreateProgram();
    gl.AttachShader(program, vs);
    gl.AttachShader(program, fs);
    gl.LinkProgram(program);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(gl.GetProgramiv, gl.GetProgramInfoLog, program);
        gl.DeleteProgram(program);
        throw std::runtime_error("shader program " + base + " does not link: " + log);
    }
    return program;
}

struct Attribute {
    GLuint index;
    GLint components;
    GLenum type;
    bool normalised;
    std::size_t offset;
};

/// A program with its VAO and instance buffer: every attribute advances per instance.
struct InstancedPass {
    GLuint program = 0, vao = 0, buffer = 0;
    GLint viewport = -1;

    void create(const GlFunctions& gl, const char* vertex, const char* fragment, const char* name, GLsizei stride,
                std::initializer_list<Attribute> attributes) {
        program = linkProgram(gl, vertex, fragment, name);
        viewport = gl.GetUniformLocation(program, "u_viewport");
        gl.GenVertexArrays(1, &vao);
        gl.GenBuffers(1, &buffer);
        gl.BindVertexArray(vao);
        gl.BindBuffer(GL_ARRAY_BUFFER, buffer);
        for (const Attribute& a : attributes) {
            gl.EnableVertexAttribArray(a.index);
            gl.VertexAttribPointer(a.index, a.components, a.type, a.normalised ? GL_TRUE : GL_FALSE, stride,
                                   reinterpret_cast<const void*>(a.offset));
            gl.VertexAttribDivisor(a.index, 1);
        }
        gl.BindVertexArray(0);
    }

    void destroy(const GlFunctions& gl) {
        if (buffer) gl.DeleteBuffers(1, &buffer);
        if (vao) gl.DeleteVertexArrays(1, &vao);
        if (program) gl.DeleteProgram(program);
        buffer = vao = program = 0;
    }

    /// Uploads the instances (one glBufferData, orphaning last frame's store) and draws them.
    template <class T>
    void draw(const GlFunctions& gl, const std::vector<T>& instances, int width, int height) {
        if (instances.empty()) return;
        gl.UseProgram(program);
        gl.Uniform2f(viewport, float(width), float(height));
        gl.BindVertexArray(vao);
        gl.BindBuffer(GL_ARRAY_BUFFER, buffer);
        gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(instances.size() * sizeof(T)), instances.data(), GL_STREAM_DRAW);
        // 4 vertices: a quad per instance (an octagon per disc was measured slower on llvmpipe).
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, GLsizei(instances.size()));
    }
};

/// A colour renderbuffer in a framebuffer object.
struct Target {
    GLuint framebuffer = 0, renderbuffer = 0;
    int width = 0, height = 0;

    void create(const GlFunctions& gl, int w, int h, int samples) {
        gl.GenRenderbuffers(1, &renderbuffer);
        gl.BindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
        if (samples > 0)
            gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
        else
            gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
        gl.GenFramebuffers(1, &framebuffer);
        gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer);
        gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, renderbuffer);
        const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE) {
            destroy(gl);
            std::ostringstream os;
            os << "GL: framebuffer " << w << 'x' << h << " with " << samples << " samples is incomplete (status 0x"
               << std::hex << status << ')';
            throw std::runtime_error(os.str());
        }
        width = w;
        height = h;
    }

    void destroy(const GlFunctions& gl) {
        if (framebuffer) gl.DeleteFramebuffers(1, &framebuffer);
        if (renderbuffer) gl.DeleteRenderbuffers(1, &renderbuffer);
        framebuffer = renderbuffer = 0;
        width = height = 0;
    }
};

}  // namespace

// ------------------------------------------------------------------------------ Impl

struct Renderer::Impl {
    RendererOptions options;
    std::unique_ptr<GlContext> context;
    const GlFunctions* gl = nullptr;
    int maxSize = 0;

    InstancedPass discPass, segmentPass, textPass;
    GLint atlasSizeUniform = -1;
    GLuint atlasTexture = 0;
    int atlasTextureHeight = 0;
    std::unique_ptr<GlyphAtlas> atlas;

    Target resolved;     // single-sample: read back from
    Target multisample;  // drawn into when options.msaaSamples > 0

    std::vector<DiscInstance> discs;
    std::vector<SegmentInstance> segments;
    std::vector<GlyphInstance> glyphs;
    Timings timings;

    explicit Impl(const RendererOptions& o) : options(o) {
        if (options.msaaSamples == 1) options.msaaSamples = 0;
        const int s = options.msaaSamples;
        if (s != 0 && s != 2 && s != 4 && s != 8)
            throw std::invalid_argument("msaaSamples must be 0 or 4 (or 2, 8), not " + std::to_string(s));
        GlContextOptions co;
        co.backend = options.backend;
        context = createGlContext(co);
        gl = &context->gl();
        try {
            setup();
        } catch (...) {
            teardown();
            throw;
        }
    }

    ~Impl() {
        try {
            context->makeCurrent();
            teardown();
        } catch (...) {
            // Destroying the context frees everything anyway.
        }
    }

    void setup() {
        const GlFunctions& g = *gl;
        GLint maxRenderbuffer = 0, maxViewport[2] = {0, 0}, maxSamples = 0;
        g.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxRenderbuffer);
        g.GetIntegerv(GL_MAX_VIEWPORT_DIMS, maxViewport);
        g.GetIntegerv(GL_MAX_SAMPLES, &maxSamples);
        maxSize = std::min({maxRenderbuffer, maxViewport[0], maxViewport[1]});
        if (options.msaaSamples > maxSamples)
            throw std::invalid_argument("msaaSamples " + std::to_string(options.msaaSamples) + ": the " +
                                        glBackendName(context->backend()) + " context has at most " +
                                        std::to_string(maxSamples));
        using namespace shaders;
        discPass.create(g, kShader_disc_vert, kShader_disc_frag, "disc", sizeof(DiscInstance),
                        {{0, 4, GL_FLOAT, false, offsetof(DiscInstance, x)},
                         {1, 4, GL_UNSIGNED_BYTE, true, offsetof(DiscInstance, fill)},
                         {2, 4, GL_UNSIGNED_BYTE, true, offsetof(DiscInstance, outline)}});
        segmentPass.create(g, kShader_segment_vert, kShader_segment_frag, "segment", sizeof(SegmentInstance),
                           {{0, 4, GL_FLOAT, false, offsetof(SegmentInstance, fromX)},
                            {1, 4, GL_FLOAT, false, offsetof(SegmentInstance, halfWidth)},
                            {2, 4, GL_UNSIGNED_BYTE, true, offsetof(SegmentInstance, colour)}});
        textPass.create(g, kShader_text_vert, kShader_text_frag, "text", sizeof(GlyphInstance),
                        {{0, 4, GL_FLOAT, false, offsetof(GlyphInstance, left)},
                         {1, 4, GL_FLOAT, false, offsetof(GlyphInstance, texLeft)},
                         {2, 4, GL_UNSIGNED_BYTE, true, offsetof(GlyphInstance, colour)}});
        atlasSizeUniform = g.GetUniformLocation(textPass.program, "u_atlasSize");
        g.UseProgram(textPass.program);
        g.Uniform1i(g.GetUniformLocation(textPass.program, "u_atlas"), 0);
        g.UseProgram(0);
        checkError("setting up the renderer");
    }

    void teardown() {
        const GlFunctions& g = *gl;
        discPass.destroy(g);
        segmentPass.destroy(g);
        textPass.destroy(g);
        if (atlasTexture) g.DeleteTextures(1, &atlasTexture);
        atlasTexture = 0;
        resolved.destroy(g);
        multisample.destroy(g);
    }

    void checkError(const char* what) const {
        const GLenum e = gl->GetError();
        if (e != GL_NO_ERROR) {
            std::ostringstream os;
            os << "GL error 0x" << std::hex << e << " while " << what;
            throw std::runtime_error(os.str());
        }
    }

    void ensureTargets(int w, int h) {
        if (resolved.width == w && resolved.height == h) return;
        resolved.destroy(*gl);
        multisample.destroy(*gl);
        resolved.create(*gl, w, h, 0);
        if (options.msaaSamples > 0) multisample.create(*gl, w, h, options.msaaSamples);
    }

    // ------------------------------------------------------------- instance building

    void buildDiscs(const Frame& frame, const PixelFromWorld& t) {
        discs.clear();
        discs.reserve(frame.discs.size());
        for (const Disc& d : frame.discs) {
            const double r = d.radius * t.scale;
            if (!(r > 0.0) || !std::isfinite(r) || !isFinite(d.centre)) continue;
            if (d.fill.a == 0 && d.outline.a == 0) continue;
            const Point c = t.apply(d.centre);
            const double w = d.outline.a == 0 || !(d.outlineWidth > 0.0) ? 0.0 : std::min(d.outlineWidth, r);
            discs.push_back({float(c.x), float(c.y), float(r), float(w), d.fill, d.outline});
        }
    }

    void addSegment(Point from, Point to, double width, Rgba colour, bool roundCaps, bool arrow) {
        if (colour.a == 0 || !(width > 0.0) || !std::isfinite(width) || !isFinite(from) || !isFinite(to)) return;
        float headLength = 0.0f, headHalf = 0.0f;
        float flags = roundCaps ? kRoundCapsFlag : 0.0f;
        if (arrow) {
            const double length = std::hypot(to.x - from.x, to.y - from.y);
            if (length > 1e-6) {
                double h = std::max(4.0 * width, 6.0);
                h = std::min(h, length);
                headLength = float(h);
                headHalf = float(0.4 * h);
                flags += kArrowFlag;
            }
        }
        segments.push_back({float(from.x), float(from.y), float(to.x), float(to.y), float(0.5 * width), headLength,
                            headHalf, flags, colour});
    }

    void buildSegments(const Frame& frame, const PixelFromWorld& t) {
        segments.clear();
        segments.reserve(frame.segments.size());
        for (const Segment& s : frame.segments)
            addSegment(t.apply(s.from), t.apply(s.to), s.width, s.colour, s.cap == LineCap::Round, s.arrowHead);
        // Polylines over the segments: same buffer, later instances, so drawn after.
        for (const Polyline& p : frame.polylines) {
            if (p.points.size() == 1)
                addSegment(t.apply(p.points[0]), t.apply(p.points[0]), p.width, p.colour, true, false);
            for (std::size_t k = 1; k < p.points.size(); ++k)
                addSegment(t.apply(p.points[k - 1]), t.apply(p.points[k]), p.width, p.colour, true, false);
        }
    }

    void buildGlyphs(const Frame& frame, const PixelFromWorld& t) {
        glyphs.clear();
        if (frame.labels.empty()) return;
        if (!atlas)
            atlas = std::make_unique<GlyphAtlas>(options.fontPath.empty() ? GRAINREEL_DEFAULT_FONT : options.fontPath);
        for (const Label& label : frame.labels) {
            if (label.colour.a == 0 || label.text.empty()) continue;
            const Point at = label.inPixels ? label.position : t.apply(label.position);
            if (!isFinite(at)) continue;
            layoutLabel(label, at);
        }
    }

    void layoutLabel(const Label& label, Point at) {
        const int px = GlyphAtlas::pixelSize(label.size);
        const GlyphAtlas::Metrics& m = atlas->metrics(px);
        // Lines, with their advance widths (26.6).
        std::vector<std::vector<char32_t>> lines(1);
        for (char32_t cp : decodeUtf8(label.text)) {
            if (cp == U'\n')
                lines.emplace_back();
            else if (cp != U'\r')
                lines.back().push_back(cp);
        }
        std::vector<long> widths;
        long boxWidth = 0;
        for (const auto& line : lines) {
            long w = 0;
            FT_UInt previous = 0;
            for (char32_t cp : line) {
                const GlyphAtlas::Glyph& g = atlas->glyph(px, cp);
                w += atlas->kerning(px, previous, g.index) + g.advance;
                previous = g.index;
            }
            widths.push_back(w);
            boxWidth = std::max(boxWidth, w);
        }
        const double boxW = boxWidth / 64.0;
        const double boxH = (m.ascender - m.descender + long(lines.size() - 1) * m.lineHeight) / 64.0;
        double left = at.x, top = at.y;
        int column = 0;  // 0 left, 1 centre, 2 right
        switch (label.anchor) {
        case Anchor::TopLeft: break;
        case Anchor::TopCentre: column = 1; break;
        case Anchor::TopRight: column = 2; break;
        case Anchor::CentreLeft: top -= 0.5 * boxH; break;
        case Anchor::Centre:
            column = 1;
            top -= 0.5 * boxH;
            break;
        case Anchor::CentreRight:
            column = 2;
            top -= 0.5 * boxH;
            break;
        case Anchor::BottomLeft: top -= boxH; break;
        case Anchor::BottomCentre:
            column = 1;
            top -= boxH;
            break;
        case Anchor::BottomRight:
            column = 2;
            top -= boxH;
            break;
        }
        left -= 0.5 * column * boxW;
        for (std::size_t i = 0; i < lines.size(); ++i) {
            // Pen on whole pixels: glyph bitmaps map 1:1 onto framebuffer pixels.
            const double lineLeft = left + 0.5 * column * (boxW - widths[i] / 64.0);
            const long baseline = std::lround(top + (m.ascender + long(i) * m.lineHeight) / 64.0);
            long pen = std::lround(lineLeft) * 64;
            FT_UInt previous = 0;
            for (char32_t cp : lines[i]) {
                const GlyphAtlas::Glyph& g = atlas->glyph(px, cp);
                pen += atlas->kerning(px, previous, g.index);
                previous = g.index;
                if (g.width > 0) {
                    const float x0 = float((pen + 32) / 64 + g.left);
                    const float y0 = float(baseline - g.top);
                    glyphs.push_back({x0, y0, x0 + float(g.width), y0 + float(g.height), float(g.x), float(g.y),
                                      float(g.x + g.width), float(g.y + g.height), label.colour});
                }
                pen += g.advance;
            }
        }
    }

    void uploadAtlas() {
        const GlFunctions& g = *gl;
        if (!atlasTexture) {
            g.GenTextures(1, &atlasTexture);
            g.BindTexture(GL_TEXTURE_2D, atlasTexture);
            g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        }
        g.ActiveTexture(GL_TEXTURE0);
        g.BindTexture(GL_TEXTURE_2D, atlasTexture);
        g.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
        if (atlasTextureHeight != atlas->height()) {
            g.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, GlyphAtlas::kWidth, atlas->height(), 0, GL_RED, GL_UNSIGNED_BYTE,
                         atlas->pixels());
            atlasTextureHeight = atlas->height();
        } else if (atlas->dirtyTop() < atlas->dirtyBottom()) {
            const int top = atlas->dirtyTop();
            g.TexSubImage2D(GL_TEXTURE_2D, 0, 0, top, GlyphAtlas::kWidth, atlas->dirtyBottom() - top, GL_RED,
                            GL_UNSIGNED_BYTE, atlas->pixels() + std::size_t(top) * GlyphAtlas::kWidth);
        }
        atlas->markClean();
    }

    // -------------------------------------------------------------------- rendering

    void render(const Frame& frame, Image& out) {
        using Clock = std::chrono::steady_clock;
        const auto start = Clock::now();
        context->makeCurrent();
        const GlFunctions& g = *gl;
        const int w = frame.width, h = frame.height;
        if (w < 1 || h < 1 || w > maxSize || h > maxSize) {
            std::ostringstream os;
            os << "frame size " << w << 'x' << h << " outside 1.." << maxSize << " (" << context->description() << ')';
            throw std::invalid_argument(os.str());
        }
        ensureTargets(w, h);
        const PixelFromWorld t = pixelFromWorld(frame);
        buildDiscs(frame, t);
        buildSegments(frame, t);
        buildGlyphs(frame, t);

        g.BindFramebuffer(GL_FRAMEBUFFER, options.msaaSamples > 0 ? multisample.framebuffer : resolved.framebuffer);
        g.Viewport(0, 0, w, h);
        const Rgba bg = frame.background;
        const float alpha = bg.a / 255.0f;
        g.ClearColor(bg.r / 255.0f * alpha, bg.g / 255.0f * alpha, bg.b / 255.0f * alpha, alpha);
        g.Clear(GL_COLOR_BUFFER_BIT);
        g.Enable(GL_BLEND);
        g.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

        discPass.draw(g, discs, w, h);
        segmentPass.draw(g, segments, w, h);
        if (!glyphs.empty()) {
            uploadAtlas();
            g.UseProgram(textPass.program);
            g.Uniform2f(atlasSizeUniform, float(GlyphAtlas::kWidth), float(atlasTextureHeight));
            textPass.draw(g, glyphs, w, h);
        }
        g.BindVertexArray(0);

        if (options.msaaSamples > 0) {
            g.BindFramebuffer(GL_READ_FRAMEBUFFER, multisample.framebuffer);
            g.BindFramebuffer(GL_DRAW_FRAMEBUFFER, resolved.framebuffer);
            g.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        }
        g.Finish();
        const auto drawn = Clock::now();

        // Readback: the flipped projection put the image's top row in window row 0, which
        // glReadPixels returns first.
        out.width = w;
        out.height = h;
        out.pixels.resize(std::size_t(w) * h * 4);
        g.BindFramebuffer(GL_READ_FRAMEBUFFER, resolved.framebuffer);
        g.ReadBuffer(GL_COLOR_ATTACHMENT0);
        g.PixelStorei(GL_PACK_ALIGNMENT, 4);
        g.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out.pixels.data());
        checkError("rendering a frame");
        if (bg.a != 255) unpremultiply(out);
        const auto done = Clock::now();
        timings.drawMs = std::chrono::duration<double, std::milli>(drawn - start).count();
        timings.readbackMs = std::chrono::duration<double, std::milli>(done - drawn).count();
    }

    static void unpremultiply(Image& image) {
        std::uint8_t* p = image.pixels.data();
        const std::size_t n = std::size_t(image.width) * image.height;
        for (std::size_t k = 0; k < n; ++k, p += 4) {
            const unsigned a = p[3];
            if (a == 0 || a == 255) continue;
            for (int c = 0; c < 3; ++c) p[c] = std::uint8_t(std::min(255u, (p[c] * 255u + a / 2) / a));
        }
    }
};

// --------------------------------------------------------------------------- Renderer

Renderer::Renderer(const RendererOptions& options) : m_impl(std::make_unique<Impl>(options)) {}
Renderer::~Renderer() = default;

GlBackend Renderer::backend() const { return m_impl->context->backend(); }

std::string Renderer::glVersion() const {
    m_impl->context->makeCurrent();
    return m_impl->context->description();
}

Image Renderer::render(const Frame& frame) {
    Image image;
    m_impl->render(frame, image);
    return image;
}

void Renderer::render(const Frame& frame, Image& out) { m_impl->render(frame, out); }

Renderer::Timings Renderer::lastTimings() const { return m_impl->timings; }

}  // namespace grainreel::render
