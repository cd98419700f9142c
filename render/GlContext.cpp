#include "render/GlContext.hpp"

// OSMesa's header pulls in GL/gl.h; the gl* prototypes it declares are never called (see
// GlContext.hpp): only OSMesa* and egl* functions are linked directly.
#include <GL/osmesa.h>
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace grainreel::render {

GlBackend parseGlBackend(const std::string& name) {
    if (name == "auto") return GlBackend::Auto;
    if (name == "osmesa") return GlBackend::OSMesa;
    if (name == "egl") return GlBackend::Egl;
    throw std::invalid_argument("unknown GL backend '" + name + "' (expected osmesa, egl or auto)");
}

const char* glBackendName(GlBackend backend) {
    switch (backend) {
    case GlBackend::Auto: return "auto";
    case GlBackend::OSMesa: return "osmesa";
    case GlBackend::Egl: return "egl";
    }
    return "?";
}

std::string GlContext::description() const {
    auto str = [this](GLenum e) {
        const auto* s = reinterpret_cast<const char*>(m_gl.GetString(e));
        return std::string(s ? s : "?");
    };
    return str(GL_VERSION) + " / " + str(GL_RENDERER);
}

void GlContext::loadFunctions(const char* backendName, ProcLoader loader, int major, int minor) {
#define GRAINREEL_GL_LOAD(type, name)                                                                                  \
    m_gl.name = reinterpret_cast<type>(loader("gl" #name));                                                            \
    if (!m_gl.name) throw GlUnavailable(std::string(backendName) + ": the context lacks gl" #name);
    GRAINREEL_GL_FUNCTIONS(GRAINREEL_GL_LOAD)
#undef GRAINREEL_GL_LOAD
    GLint gotMajor = 0, gotMinor = 0;
    m_gl.GetIntegerv(GL_MAJOR_VERSION, &gotMajor);
    m_gl.GetIntegerv(GL_MINOR_VERSION, &gotMinor);
    if (gotMajor * 100 + gotMinor < major * 100 + minor) {
        std::ostringstream os;
        os << backendName << ": got GL " << gotMajor << '.' << gotMinor << " (" << description() << "), need " << major
           << '.' << minor << " core";
        throw GlUnavailable(os.str());
    }
}

namespace {

// ---------------------------------------------------------------------------------- OSMesa

class OsMesaGlContext final : public GlContext {
public:
    explicit OsMesaGlContext(const GlContextOptions& o) {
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
                               o.majorVersion,
                               OSMESA_CONTEXT_MINOR_VERSION,
                               o.minorVersion,
                               0};
        m_context = OSMesaCreateContextAttribs(attribs, nullptr);
        if (!m_context) {
            std::ostringstream os;
            os << "OSMesa: OSMesaCreateContextAttribs gave no OpenGL " << o.majorVersion << '.' << o.minorVersion
               << " core-profile context (libOSMesa too old or built without"
               << " a Gallium driver such as llvmpipe?)";
            throw GlUnavailable(os.str());
        }
        try {
            makeCurrent();
            loadFunctions(
                "OSMesa", [](const char* name) -> Proc { return OSMesaGetProcAddress(name); }, o.majorVersion,
                o.minorVersion);
        } catch (...) {
            release();
            throw;
        }
    }
    ~OsMesaGlContext() override { release(); }

    GlBackend backend() const override { return GlBackend::OSMesa; }

    void makeCurrent() override {
        // The context's own colour buffer is a 1x1 dummy: the renderer draws into FBOs.
        if (!OSMesaMakeCurrent(m_context, m_dummy, GL_UNSIGNED_BYTE, 1, 1))
            throw GlUnavailable("OSMesa: OSMesaMakeCurrent failed");
    }

private:
    void release() {
        if (!m_context) return;
        if (OSMesaGetCurrentContext() == m_context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
        OSMesaDestroyContext(m_context);
        m_context = nullptr;
    }

    OSMesaContext m_context = nullptr;
    alignas(16) unsigned char m_dummy[16] = {};
};

// ------------------------------------------------------------------------------------- EGL

const char* eglErrorName(EGLint e) {
    switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: return "unknown EGL error";
    }
}

std::string eglFailure(const char* what) {
    std::ostringstream os;
    os << what << " failed (" << eglErrorName(eglGetError()) << ')';
    return os.str();
}

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
        const bool startOk = p == list || p[-1] == ' ';
        const bool endOk = p[n] == '\0' || p[n] == ' ';
        if (startOk && endOk) return true;
    }
    return false;
}

// EGL displays are per-process singletons: eglTerminate would kill every context on the display,
// so initialisations are counted and the display terminated when the last context goes.
std::mutex g_displayMutex;
std::map<EGLDisplay, int> g_displayUsers;

bool initializeDisplay(EGLDisplay display) {
    std::lock_guard lock(g_displayMutex);
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) return false;
    ++g_displayUsers[display];
    return true;
}

void releaseDisplay(EGLDisplay display) {
    std::lock_guard lock(g_displayMutex);
    auto it = g_displayUsers.find(display);
    if (it == g_displayUsers.end()) return;
    if (--it->second == 0) {
        g_displayUsers.erase(it);
        eglTerminate(display);
    }
}

class EglGlContext final : public GlContext {
public:
    explicit EglGlContext(const GlContextOptions& o) {
        try {
            create(o);
        } catch (...) {
            release();
            throw;
        }
    }
    ~EglGlContext() override { release(); }

    GlBackend backend() const override { return GlBackend::Egl; }

    void makeCurrent() override {
        if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_context))
            throw GlUnavailable("EGL: " + eglFailure("eglMakeCurrent"));
    }

private:
    void create(const GlContextOptions& o) {
        const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!clientExtensions)
            throw GlUnavailable("EGL: no client extensions (libEGL without EGL_EXT_client_extensions)");
        auto getPlatformDisplay =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!getPlatformDisplay || !hasExtension(clientExtensions, "EGL_EXT_platform_base"))
            throw GlUnavailable("EGL: EGL_EXT_platform_base is missing");

        std::string reasons;
        if (hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
            EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
            if (d != EGL_NO_DISPLAY && initializeDisplay(d))
                m_display = d;
            else
                reasons += "surfaceless platform: " + eglFailure("eglInitialize") + "; ";
        } else {
            reasons += "no EGL_MESA_platform_surfaceless; ";
        }
        if (m_display == EGL_NO_DISPLAY && hasExtension(clientExtensions, "EGL_EXT_platform_device")) {
            auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
            EGLint count = 0;
            if (queryDevices && queryDevices(0, nullptr, &count) && count > 0) {
                std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
                queryDevices(count, devices.data(), &count);
                for (EGLint i = 0; i < count && m_display == EGL_NO_DISPLAY; ++i) {
                    EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                    if (d != EGL_NO_DISPLAY && initializeDisplay(d)) m_display = d;
                }
                if (m_display == EGL_NO_DISPLAY) reasons += "no EGL device could be initialised; ";
            } else {
                reasons += "no EGL devices; ";
            }
        } else if (m_display == EGL_NO_DISPLAY) {
            reasons += "no EGL_EXT_platform_device; ";
        }
        if (m_display == EGL_NO_DISPLAY) {
            reasons.resize(reasons.size() - 2);
            throw GlUnavailable("EGL: no display (" + reasons + ")");
        }

        if (!eglBindAPI(EGL_OPENGL_API))
            throw GlUnavailable("EGL: desktop OpenGL unsupported: " + eglFailure("eglBindAPI(EGL_OPENGL_API)"));
        const char* displayExtensions = eglQueryString(m_display, EGL_EXTENSIONS);
        if (!hasExtension(displayExtensions, "EGL_KHR_surfaceless_context"))
            throw GlUnavailable("EGL: the display lacks EGL_KHR_surfaceless_context");

        EGLConfig config = EGL_NO_CONFIG_KHR;
        if (!hasExtension(displayExtensions, "EGL_KHR_no_config_context") &&
            !hasExtension(displayExtensions, "EGL_MESA_configless_context")) {
            const EGLint configAttribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                            EGL_NONE};
            EGLint n = 0;
            if (!eglChooseConfig(m_display, configAttribs, &config, 1, &n) || n < 1)
                throw GlUnavailable("EGL: no config for desktop OpenGL");
        }
        const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                         o.majorVersion,
                                         EGL_CONTEXT_MINOR_VERSION,
                                         o.minorVersion,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
        m_context = eglCreateContext(m_display, config, EGL_NO_CONTEXT, contextAttribs);
        if (m_context == EGL_NO_CONTEXT) {
            std::ostringstream os;
            os << "EGL: no OpenGL " << o.majorVersion << '.' << o.minorVersion
               << " core-profile context: " << eglFailure("eglCreateContext");
            throw GlUnavailable(os.str());
        }
        makeCurrent();
        loadFunctions(
            "EGL", [](const char* name) -> Proc { return eglGetProcAddress(name); }, o.majorVersion, o.minorVersion);
    }

    void release() {
        if (m_display == EGL_NO_DISPLAY) return;
        if (m_context != EGL_NO_CONTEXT) {
            if (eglGetCurrentContext() == m_context)
                eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglDestroyContext(m_display, m_context);
            m_context = EGL_NO_CONTEXT;
        }
        releaseDisplay(m_display);
        m_display = EGL_NO_DISPLAY;
    }

    EGLDisplay m_display = EGL_NO_DISPLAY;
    EGLContext m_context = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> createGlContext(const GlContextOptions& options) {
    switch (options.backend) {
    case GlBackend::OSMesa: return std::make_unique<OsMesaGlContext>(options);
    case GlBackend::Egl: return std::make_unique<EglGlContext>(options);
    case GlBackend::Auto: break;
    }
    std::string osmesaReason;
    try {
        return std::make_unique<OsMesaGlContext>(options);
    } catch (const GlUnavailable& e) {
        osmesaReason = e.what();
    }
    try {
        return std::make_unique<EglGlContext>(options);
    } catch (const GlUnavailable& e) {
        throw GlUnavailable("no OpenGL context (tried OSMesa, then EGL): " + osmesaReason + "; " + e.what());
    }
}

}  // namespace grainreel::render
