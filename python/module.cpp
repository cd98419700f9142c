// grainreel's Python module: a thin layer over the app's runScene. A Simulation runs the scene
// exactly as `grainreel run` does, on a thread of its own paced by app::RunPacer, so Python gets
// control back between events (run_until) and reads the engine while the run thread waits.
// No physics here: every number comes from the engine or the run's outputs.

#include "app/run/Pictures.hpp"
#include "app/run/SceneBuilder.hpp"
#include "app/run/SceneRunner.hpp"
#include "scene/SceneParser.hpp"
#include "observe/CollisionWindow.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "sim/Engine.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

namespace py = pybind11;
using namespace grainreel;

namespace {

constexpr auto kSignalPoll = std::chrono::milliseconds(50);  // Ctrl-C answers within this

struct Scene {
    scene::SceneSpec spec;
};

/// The run thread's side: it waits between events until Python allows it further.
class Pacer final : public app::RunPacer {
public:
    void attach(sim::Engine* engine) override {
        std::lock_guard lock(m_mutex);
        m_engine = engine;
    }
    double wait(const sim::Engine& engine) override {
        std::unique_lock lock(m_mutex);
        m_pacing = true;
        // The run's first wait after the relaxation comes at t = 0, before any event: a window
        // asked for sees every collision from there, as a picture's does.
        if (m_windowLength > 0.0 && !m_window && engine.now() >= 0.0 && m_engine) {
            m_window = std::make_unique<observe::CollisionWindow>(engine.size(), m_windowLength);
            m_engine->addObserver(m_window.get());
        }
        while ((m_pause || !(m_allowed > engine.now())) && !m_abandon) {
            // Answers the latest request: Python's run_until returns once this is its own.
            m_waiting = true;
            m_answered = m_request;
            m_changed.notify_all();
            m_changed.wait(lock);
        }
        m_waiting = false;
        return m_abandon ? std::numeric_limits<double>::infinity() : m_allowed;
    }
    bool abandoned() override {
        std::lock_guard lock(m_mutex);
        return m_abandon;
    }
    bool paused() override {
        std::lock_guard lock(m_mutex);
        return m_pause;
    }
    void done(const sim::Engine& engine) override {
        std::lock_guard lock(m_mutex);
        m_final = engine.states();
        if (m_window) m_finalCollisions = m_window->countsAt(engine.now());
        m_finalTime = engine.now();
        m_finalCounters = engine.counters();
    }

    std::mutex m_mutex;
    std::condition_variable m_changed;
    sim::Engine* m_engine = nullptr;
    double m_allowed = -std::numeric_limits<double>::infinity();
    bool m_pause = false;    ///< Ctrl-C: stop at the current event
    bool m_waiting = false;  ///< the run thread is blocked in wait()
    bool m_pacing = false;
    bool m_abandon =
        false;  ///< the Simulation is dropped before the run's end   ///< wait() was called: a stop is taken where the run can wait
    bool m_finished = false;       ///< runScene returned (or threw)
    std::uint64_t m_request = 0;   ///< Python's run_until calls so far
    std::uint64_t m_answered = 0;  ///< the request the run thread waits after
    bool reached() const { return m_finished || (m_waiting && m_answered == m_request); }
    std::exception_ptr m_error;
    double m_windowLength = 0.0;  ///< s; 0: no collision window
    std::unique_ptr<observe::CollisionWindow> m_window;
    std::optional<std::vector<int>> m_finalCollisions;
    std::optional<std::vector<sim::ParticleState>> m_final;
    double m_finalTime = 0.0;
    sim::Counters m_finalCounters;
    app::RunReport m_report;
};

class Simulation {
public:
    Simulation(const Scene& scene, std::string outputDir, bool pictures, double collisionWindow) : m_spec(scene.spec) {
        if (collisionWindow < 0.0 || !std::isfinite(collisionWindow))
            throw py::value_error("collision_window: " + std::to_string(collisionWindow) +
                                  " s is not allowed (a "
                                  "window in (0, inf) s, or None)");
        m_pacer.m_windowLength = collisionWindow;
        if (!pictures) {
            m_spec.movies.clear();
            m_spec.snapshots.clear();
            for (scene::TrajectorySpec& t : m_spec.trajectories)
                std::erase(t.fields, scene::TrajectoryField::Collisions);
        }
        m_options.outputDir = outputDir;
        m_options.resolvedScene = scene::resolvedSceneToml(m_spec);
        m_options.pacer = &m_pacer;
    }
    ~Simulation() {
        if (!m_thread.joinable()) return;
        {  // a Simulation dropped mid-run ends it as Ctrl-C ends `grainreel run`
            std::lock_guard lock(m_pacer.m_mutex);
            m_pacer.m_abandon = true;
            if (m_pacer.m_engine) m_pacer.m_engine->requestStop();
        }
        m_pacer.m_changed.notify_all();
        py::gil_scoped_release release;
        m_thread.join();
    }

    /// Runs until time t (s; t = 0: the relaxation), or to the end and its outputs with t = inf.
    void runUntil(double t) {
        if (!m_thread.joinable()) {
            m_pacer.m_allowed = t;
            m_pacer.m_request = 1;
            m_thread = std::thread([this] {
                try {
                    app::RunReport report = app::runScene(m_spec, m_options);
                    std::lock_guard lock(m_pacer.m_mutex);
                    m_pacer.m_report = std::move(report);
                } catch (...) {
                    std::lock_guard lock(m_pacer.m_mutex);
                    m_pacer.m_error = std::current_exception();
                }
                std::lock_guard lock(m_pacer.m_mutex);
                m_pacer.m_finished = true;
                m_pacer.m_changed.notify_all();
            });
        } else {
            std::lock_guard lock(m_pacer.m_mutex);
            m_pacer.m_pause = false;
            m_pacer.m_allowed = std::max(m_pacer.m_allowed, t);
            ++m_pacer.m_request;
        }
        m_pacer.m_changed.notify_all();
        bool interrupted = false;
        {
            py::gil_scoped_release release;
            std::unique_lock lock(m_pacer.m_mutex);
            while (!m_pacer.reached()) {
                if (m_pacer.m_changed.wait_for(lock, kSignalPoll) == std::cv_status::timeout) {
                    lock.unlock();
                    bool signalled = false;
                    {
                        py::gil_scoped_acquire acquire;
                        signalled = PyErr_CheckSignals() != 0;
                    }
                    lock.lock();
                    if (signalled) {
                        // Stop at the current event and wait there: the state stays whole.
                        interrupted = true;
                        m_pacer.m_pause = true;
                        // A steady relaxation samples its profiles at runUntil's ends and has no
                        // pause: the run then waits at t = 0, once it is relaxed.
                        const bool steady = m_spec.relax.mode == scene::RelaxMode::Steady;
                        if (m_pacer.m_engine && (!steady || m_pacer.m_pacing)) m_pacer.m_engine->requestStop();
                        ++m_pacer.m_request;
                        m_pacer.m_changed.wait(lock, [&] { return m_pacer.reached(); });
                        break;
                    }
                }
            }
        }
        if (interrupted) throw py::error_already_set();  // the KeyboardInterrupt PyErr_CheckSignals raised
        if (m_pacer.m_finished) {
            m_thread.join();
            if (m_pacer.m_error) std::rethrow_exception(std::exchange(m_pacer.m_error, nullptr));
            if (m_pacer.m_final && !m_finalEngine) {
                // The run's engine is gone with runScene; one built on its final state answers for
                // it (positions, pictures), with the walls the run had at its end.
                const std::vector<sim::ParticleState>& states = *m_pacer.m_final;
                sim::EngineConfig config = app::engineConfig(m_spec, app::largestDiameter(states));
                const auto& removeAt = m_spec.run.removeBottomAt;
                if (removeAt && *removeAt <= m_pacer.m_finalTime)
                    config.boundaries.walls[static_cast<int>(sim::Side::Bottom)].present = false;
                m_finalEngine = std::make_unique<sim::Engine>(config, states, m_pacer.m_finalTime);
            }
        }
    }

    bool finished() const { return m_pacer.m_finished; }
    double time() const {
        if (m_pacer.m_final) return m_pacer.m_finalTime;
        return m_pacer.m_engine ? m_pacer.m_engine->now() : -m_spec.relax.duration;
    }
    double duration() const { return m_spec.run.duration; }
    py::dict counts() const {
        const sim::Counters c = m_pacer.m_final ? m_pacer.m_finalCounters : engine().counters();
        py::dict d;
        d["events"] = c.events;
        d["collisions"] = c.collisions;
        d["wall_collisions"] = c.wallCollisions;
        d["tc_collisions"] = c.tcCollisions;
        d["stale_events"] = c.staleEvents;
        d["cell_crossings"] = c.cellCrossings;
        d["max_overlap"] = c.maxOverlap;
        return d;
    }
    /// One per-particle quantity at time(), in the paper's numbering (row k is particle k + 1),
    /// copied once from the engine into a new array.
    py::array_t<double> column(const std::string& name) const {
        const sim::Engine& e = engine();
        const int n = e.size();
        const auto fill = [&](int width, auto value) {
            py::array_t<double> a(width == 2 ? std::vector<py::ssize_t>{n, 2} : std::vector<py::ssize_t>{n});
            double* out = a.mutable_data();
            for (int k = 0; k < n; ++k) value(k, out + std::ptrdiff_t(width) * k);
            return a;
        };
        if (name == "positions")
            return fill(2, [&](int k, double* o) {
                const sim::Vec2 r = e.position(k);
                o[0] = r.x(), o[1] = r.y();
            });
        if (name == "velocities")
            return fill(2, [&](int k, double* o) {
                const sim::Vec2 v = e.velocity(k);
                o[0] = v.x(), o[1] = v.y();
            });
        if (name == "omega") return fill(1, [&](int k, double* o) { *o = e.omega(k); });
        if (name == "diameters") return fill(1, [&](int k, double* o) { *o = e.diameter(k); });
        if (name == "masses") return fill(1, [&](int k, double* o) { *o = e.mass(k); });
        throw py::value_error("no per-particle column " + name);
    }
    int size() const { return engine().size(); }
    py::dict summary() const {
        if (!m_pacer.m_finished) throw std::runtime_error("the run is not finished: run() first");
        return py::module_::import("json").attr("loads")(m_pacer.m_report.summary.dump());
    }
    std::string outputDir() const {
        if (m_pacer.m_finished) return m_pacer.m_report.outputDir.string();
        return (m_options.outputDir.empty() ? std::filesystem::path("out") / m_spec.name : m_options.outputDir)
            .string();
    }

    /// Collisions per particle in the last collision_window (particles and walls), a copy.
    std::vector<int> collisions() const {
        if (m_pacer.m_finalCollisions) return *m_pacer.m_finalCollisions;
        if (m_pacer.m_windowLength <= 0.0)
            throw std::runtime_error("no collision window: Simulation(..., collision_window=1e-3)");
        engine();
        if (!m_pacer.m_window) throw std::runtime_error("collisions are counted from t = 0: relax() first");
        return m_pacer.m_window->countsAt(engine().now());
    }

    /// The picture of a movie frame (app/Pictures) of this style at time(), as RGBA rows.
    py::array_t<std::uint8_t> render(const std::string& colour, int width, int height, double maxCollisions,
                                     const std::string& backend) {
        scene::MovieSpec movie;
        movie.width = width;
        movie.height = height;
        const auto names = {"collisions", "spin", "speed", "omega", "plain"};
        const scene::ColourMode modes[] = {scene::ColourMode::Collisions, scene::ColourMode::Spin,
                                           scene::ColourMode::Speed, scene::ColourMode::Omega,
                                           scene::ColourMode::Plain};
        int mode = 0;
        for (const char* name : names) {
            if (colour == name) break;
            ++mode;
        }
        if (mode == 5 || width < 16 || height < 16 || width > 7680 || height > 7680 || !(maxCollisions > 0.0))
            throw py::value_error(
                "render: colour " + colour + ", " + std::to_string(width) + " x " + std::to_string(height) +
                " px: allowed colours \"collisions\", \"spin\", \"speed\", \"omega\", \"plain\", sizes 16-7680 "
                "px, max_collisions > 0");
        movie.style.colour = modes[mode];
        movie.style.maxCollisions = maxCollisions;
        std::vector<int> counts;
        if (movie.style.colour == scene::ColourMode::Collisions) {
            counts = collisions();
            movie.style.collisionWindow = m_pacer.m_windowLength;
        }
        const sim::Engine& e = engine();
        app::PanelInputs in{e, movie.style, e.now()};
        if (!counts.empty()) in.collisionCounts = &counts;
        in.pixelScale = app::pixelScaleOf(height, 1080);
        const render::Frame frame = app::movieFrame(movie, in, app::pictureView(movie.style, e, m_spec.run.duration));
        if (!m_renderer || m_backend != backend) {
            render::RendererOptions options;
            options.backend = render::parseGlBackend(backend);
            m_renderer = std::make_unique<render::Renderer>(options);
            m_backend = backend;
        }
        const render::Image image = m_renderer->render(frame);
        py::array_t<std::uint8_t> pixels({image.height, image.width, 4});
        std::memcpy(pixels.mutable_data(), image.pixels.data(), image.pixels.size());
        return pixels;
    }

private:
    const sim::Engine& engine() const {
        if (m_finalEngine) return *m_finalEngine;
        if (!m_pacer.m_engine || !m_pacer.m_waiting)
            throw std::runtime_error("no state yet: call relax(), run_until(t) or run() first");
        return *m_pacer.m_engine;
    }

    scene::SceneSpec m_spec;
    app::RunOptions m_options;
    Pacer m_pacer;
    std::thread m_thread;
    std::unique_ptr<sim::Engine> m_finalEngine;
    std::unique_ptr<render::Renderer> m_renderer;  ///< made at the first render(), on the caller's thread
    std::string m_backend;
};

}  // namespace

PYBIND11_MODULE(_grainreel, m) {
    m.doc() = "grainreel's C++ core; use the grainreel package";
    static py::exception<scene::SceneError> sceneError(m, "SceneError", PyExc_ValueError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const scene::SceneError& e) {
            py::list problems;
            for (const std::string& text : e.problems()) problems.append(text);
            py::object error = py::handle(sceneError.ptr())(py::str(e.what()));
            error.attr("problem_lines") = problems;
            PyErr_SetObject(sceneError.ptr(), error.ptr());
        }
    });

    // The grainreel command for sweeps and trade-offs: this build's, and where cmake --install puts it.
    m.attr("build_binary") = GRAINREEL_BUILD_BINARY;
    m.attr("installed_binary") = GRAINREEL_INSTALLED_BINARY;
    m.def("write_png",
          [](py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> pixels, const std::string& path) {
              if (pixels.ndim() != 3 || pixels.shape(2) != 4)
                  throw py::value_error("write_png: an H x W x 4 uint8 array");
              render::Image image(int(pixels.shape(1)), int(pixels.shape(0)));
              std::memcpy(image.pixels.data(), pixels.data(), image.pixels.size());
              render::writePng(path, image);
          });

    py::class_<Scene>(m, "Scene")
        .def_static(
            "load",
            [](const std::string& path, const std::vector<std::string>& overrides) {
                return Scene{scene::parseSceneFile(path, scene::parseOverrides(overrides))};
            },
            py::arg("path"), py::arg("overrides") = std::vector<std::string>{})
        .def_static(
            "from_toml",
            [](const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
                return Scene{scene::parseSceneText(text, source, scene::parseOverrides(overrides))};
            },
            py::arg("text"), py::arg("source"), py::arg("overrides") = std::vector<std::string>{})
        .def("check", [](const Scene& s) { app::initialState(s.spec); })
        .def_property_readonly("name", [](const Scene& s) { return s.spec.name; })
        .def_property_readonly("duration", [](const Scene& s) { return s.spec.run.duration; })
        .def_property_readonly("warnings", [](const Scene& s) { return s.spec.warnings; })
        .def("resolved_toml", [](const Scene& s) { return scene::resolvedSceneToml(s.spec); });

    py::class_<Simulation>(m, "Simulation")
        .def(py::init<const Scene&, std::string, bool, double>(), py::arg("scene"), py::arg("output_dir") = "",
             py::arg("pictures") = true, py::arg("collision_window") = 0.0)
        .def("collisions",
             [](const Simulation& sim) {
                 const std::vector<int> c = sim.collisions();
                 return py::array_t<int>(py::ssize_t(c.size()), c.data());
             })
        .def("render", &Simulation::render, py::arg("colour"), py::arg("width"), py::arg("height"),
             py::arg("max_collisions"), py::arg("backend"))
        .def("run_until", &Simulation::runUntil, py::arg("t"))
        .def_property_readonly("finished", &Simulation::finished)
        .def_property_readonly("time", &Simulation::time)
        .def_property_readonly("duration", &Simulation::duration)
        .def_property_readonly("counts", &Simulation::counts)
        .def_property_readonly("output_dir", &Simulation::outputDir)
        .def("summary", &Simulation::summary)
        .def("column", &Simulation::column, py::arg("name"))
        .def("ids", [](const Simulation& sim) {
            py::array_t<std::int64_t> ids(sim.size());
            for (py::ssize_t k = 0; k < ids.size(); ++k) ids.mutable_data()[k] = k + 1;
            return ids;
        });
}
