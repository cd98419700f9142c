#pragma once
/// A headless OpenGL context (GL 3.3+ core profile) with two backends chosen at run time:
///   - OSMesa: Mesa's off-screen GL (OSMesaCreateContextAttribs, core profile). The context is
///     bound to a 1x1 dummy buffer; all drawing goes to framebuffer objects.
///   - EGL: surfaceless (EGL_MESA_platform_surfaceless), else an EGL device
///     (EGL_EXT_platform_device); eglBindAPI(EGL_OPENGL_API), core profile, no surface.
/// libOSMesa and libEGL/libOpenGL both export gl* symbols, so nothing here calls a gl* symbol
/// directly: every GL entry point is loaded through the backend's get-proc-address
/// (OSMesaGetProcAddress / eglGetProcAddress) into GlFunctions. Internal to render/.

#include "render/Renderer.hpp"  // GlBackend, GlUnavailable

#if __has_include(<GL/glcorearb.h>)
#include <GL/glcorearb.h>
#else
#include <GL/gl.h>
#include <GL/glext.h>
#endif

#include <memory>
#include <string>

namespace grainreel::render {

/// Every GL function render/ uses: X(type, name) gives member `name` loaded from "gl" #name.
#define GRAINREEL_GL_FUNCTIONS(X)                                                                                      \
    X(PFNGLGETSTRINGPROC, GetString)                                                                                   \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                                                                               \
    X(PFNGLGETERRORPROC, GetError)                                                                                     \
    X(PFNGLCLEARPROC, Clear)                                                                                           \
    X(PFNGLCLEARCOLORPROC, ClearColor)                                                                                 \
    X(PFNGLVIEWPORTPROC, Viewport)                                                                                     \
    X(PFNGLENABLEPROC, Enable)                                                                                         \
    X(PFNGLDISABLEPROC, Disable)                                                                                       \
    X(PFNGLBLENDFUNCPROC, BlendFunc)                                                                                   \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                                                                               \
    X(PFNGLREADPIXELSPROC, ReadPixels)                                                                                 \
    X(PFNGLREADBUFFERPROC, ReadBuffer)                                                                                 \
    X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                                                               \
    X(PFNGLFLUSHPROC, Flush)                                                                                           \
    X(PFNGLFINISHPROC, Finish)                                                                                         \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                                                                       \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                                                                 \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                                                                       \
    X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)                                                       \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                                                         \
    X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                                                                       \
    X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                                                                     \
    X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                                                               \
    X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                                                                     \
    X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage)                                                               \
    X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)                                         \
    X(PFNGLCREATESHADERPROC, CreateShader)                                                                             \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                                                                             \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                                                                           \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                                                                               \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                                                                     \
    X(PFNGLDELETESHADERPROC, DeleteShader)                                                                             \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                                                           \
    X(PFNGLATTACHSHADERPROC, AttachShader)                                                                             \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                                                                               \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                                                             \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                                                                   \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                                                           \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                                                                                 \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                                                                 \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                                                                                   \
    X(PFNGLUNIFORM2FPROC, Uniform2f)                                                                                   \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                                                                       \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                                                                 \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                                                                       \
    X(PFNGLGENBUFFERSPROC, GenBuffers)                                                                                 \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                                                           \
    X(PFNGLBINDBUFFERPROC, BindBuffer)                                                                                 \
    X(PFNGLBUFFERDATAPROC, BufferData)                                                                                 \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                                                               \
    X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)                                                               \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)                                                       \
    X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)                                                               \
    X(PFNGLGENTEXTURESPROC, GenTextures)                                                                               \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)                                                                         \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                                                                               \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                                                           \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                                                                 \
    X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                                                                           \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)

/// The loaded entry points: gl.Clear(GL_COLOR_BUFFER_BIT) etc. All non-null once loaded.
struct GlFunctions {
#define GRAINREEL_GL_MEMBER(type, name) type name = nullptr;
    GRAINREEL_GL_FUNCTIONS(GRAINREEL_GL_MEMBER)
#undef GRAINREEL_GL_MEMBER
};

struct GlContextOptions {
    GlBackend backend = GlBackend::Auto;  ///< Auto: OSMesa, then EGL
    int majorVersion = 3;                 ///< the least core-profile version accepted
    int minorVersion = 3;
};

class GlContext {
public:
    virtual ~GlContext() = default;
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    virtual GlBackend backend() const = 0;
    /// Makes this context current on the calling thread (call before any GL work: two contexts
    /// in one process, e.g. OSMesa and EGL, share the process-wide GL dispatch).
    virtual void makeCurrent() = 0;

    const GlFunctions& gl() const { return m_gl; }
    /// "4.5 (Core Profile) Mesa 22.3.6 / llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string description() const;

protected:
    GlContext() = default;
    using Proc = void (*)();
    using ProcLoader = Proc (*)(const char* name);
    /// Loads every GlFunctions member through `loader` (the context must be current); throws
    /// GlUnavailable naming the backend and the first missing function, or a GL version below
    /// major.minor.
    void loadFunctions(const char* backendName, ProcLoader loader, int major, int minor);

private:
    GlFunctions m_gl;
};

/// Creates and makes current a context. Throws GlUnavailable naming the backend(s) and why;
/// for Auto, the message gives both backends' reasons.
std::unique_ptr<GlContext> createGlContext(const GlContextOptions& options = {});

}  // namespace grainreel::render
