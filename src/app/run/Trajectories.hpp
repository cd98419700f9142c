#pragma once
/// [[trajectory]] requests: per-particle frames written as the run goes, in formats that viewers
/// and analysis libraries read (docs/scene.md, "Trajectories"):
///
/// - extxyz: NAME.extxyz, extended XYZ frames appended to one file (OVITO, ASE);
/// - gsd: NAME.gsd, HOOMD-blue's GSD file layer 2.0 with the HOOMD schema 1.4, written to the
///   published specification (OVITO, HOOMD, freud, the gsd package);
/// - vtp: NAME_NNNNNN.vtp, one VTK XML PolyData file a frame, and NAME.pvd, the time collection
///   that ParaView opens.
///
/// The plane x-z of the simulation is written as 3D with y = 0. The files follow the run's output
/// rules (OutputFiles): every file is a temporary until the run commits; at a checkpoint the
/// .vtp frames so far are put in place. A checkpoint keeps what was written, so a
/// resumed run writes the same bytes as one that was never interrupted. Memory does not grow with
/// the number of frames beyond a GSD index entry per chunk (32 bytes).

#include "app/OutputFiles.hpp"
#include "app/run/Timetable.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace grainreel::app {

/// Throws std::runtime_error naming the path when a trajectory's file in dir could not be put in
/// place (a folder or another non-file of that name is there, or dir is not writable): called
/// before the run starts, so that the error does not come after it.
void checkTrajectoryPaths(const scene::SceneSpec& spec, const std::filesystem::path& dir);

/// The files a trajectory writes in the output folder, in order (vtp: the collection only).
std::string trajectoryFileName(const scene::TrajectorySpec& trajectory);

class Trajectories {
public:
    /// Per particle (input index): collisions in the last window at now(), from the picture that
    /// already counts them; asked for only when a trajectory writes "collisions".
    using CollisionCounts = std::function<const std::vector<int>&()>;

    /// Call at t = 0 (or on resuming, before Timetable::readState). Throws std::invalid_argument
    /// when a trajectory names a particle the scene does not have (a start file's count).
    Trajectories(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out,
                 CollisionCounts collisionCounts);
    ~Trajectories();
    Trajectories(const Trajectories&) = delete;
    Trajectories& operator=(const Trajectories&) = delete;

    /// Completes every file for the frames written (the GSD index, the .pvd collection).
    void finish();
    /// The outputs, for summary.json.
    const std::vector<std::string>& outputs() const { return m_outputs; }
    /// For a checkpoint: the frames so far (their bytes, or the names of the files put in place).
    void writeState(sim::StateWriter& out);
    /// Restores into Trajectories made for the same scene; a missing .vtp is named in warnings.
    void readState(sim::StateReader& in, std::vector<std::string>& warnings);

    class Writer;  ///< one format's frames (Trajectories.cpp)

private:
    std::vector<std::unique_ptr<Writer>> m_writers;
    std::vector<std::string> m_outputs;
};

}  // namespace grainreel::app
