#include "app/run/RelaxedState.hpp"

#include "app/run/Checkpoint.hpp"
#include "app/OutputFiles.hpp"
#include "observe/Csv.hpp"
#include "scene/SceneParser.hpp"

#include "sim/BinaryState.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

constexpr const char* kColumns = "id,x,z,vx,vz,omega,d,m";

}  // namespace

std::string hashText(std::uint64_t hash) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash));
    return buf;
}

std::uint64_t preparationHash(const scene::SceneSpec& spec) {
    // The scene less what the relaxation never sees: materials and plate friction (it is elastic
    // and smooth), the run after t = 0 (but its stall rate), pictures, figures, names.
    scene::SceneSpec prep;
    prep.seed = spec.seed;
    prep.particles = spec.particles;
    prep.lattice = spec.lattice;
    prep.start = spec.start;
    prep.container = spec.container;
    prep.container.plateFriction = 0.0;  // acts in inelastic collisions only
    prep.gravity = spec.gravity;
    prep.relax = spec.relax;
    prep.engine = spec.engine;
    prep.run.stallRate = spec.run.stallRate;
    prep.name = "preparation";
    return sceneHash(scene::resolvedSceneToml(prep), spec.start ? spec.start->file : "");
}

void writeRelaxedState(const fs::path& file, const RelaxedState& state) {
    std::ostringstream csv;
    csv << kColumns << '\n';
    for (std::size_t k = 0; k < state.particles.size(); ++k) {
        const sim::ParticleState& p = state.particles[k];
        csv << (k + 1);
        for (double x : {p.position.x(), p.position.y(), p.velocity.x(), p.velocity.y(), p.omega, p.diameter, p.mass}) {
            csv << ',';
            observe::writeNumber(csv, x);
        }
        csv << '\n';
    }
    nlohmann::ordered_json j;
    j["format"] = "grainreel relaxed state";
    j["version"] = 1;
    j["preparation_hash"] = hashText(state.preparationHash);
    j["particles"] = state.particles.size();
    j["relax_steady"] = state.relax.steady;
    j["relax_duration"] = state.relax.duration;
    j["relax_last_change"] = state.relax.lastChange;
    j["mean_speed_after_relax"] = state.meanSpeedAfterRelax;
    j["relax_wall_seconds"] = state.seconds;
    const sim::Counters& c = state.counters;
    j["counters"] = {{"events", c.events},
                     {"collisions", c.collisions},
                     {"wall_collisions", c.wallCollisions},
                     {"tc_collisions", c.tcCollisions},
                     {"stale_events", c.staleEvents},
                     {"cell_crossings", c.cellCrossings},
                     {"resorts", c.resorts},
                     {"max_overlap", c.maxOverlap}};
    writeFileAtomically(file, csv.str());
    writeFileAtomically(fs::path(file.string() + ".json"), j.dump(2) + "\n");
}

RelaxedState readRelaxedState(const fs::path& file, std::uint64_t expectedHash) {
    const fs::path sidecar = file.string() + ".json";
    RelaxedState state;
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(readFile(sidecar));
        state.preparationHash = std::stoull(j.at("preparation_hash").get<std::string>(), nullptr, 16);
        state.relax.steady = j.at("relax_steady").get<bool>();
        state.relax.duration = j.at("relax_duration").get<double>();
        state.relax.lastChange = j.at("relax_last_change").get<double>();
        state.meanSpeedAfterRelax = j.at("mean_speed_after_relax").get<double>();
        state.seconds = j.at("relax_wall_seconds").get<double>();
        const auto& c = j.at("counters");
        state.counters.events = c.at("events").get<std::uint64_t>();
        state.counters.collisions = c.at("collisions").get<std::uint64_t>();
        state.counters.wallCollisions = c.at("wall_collisions").get<std::uint64_t>();
        state.counters.tcCollisions = c.at("tc_collisions").get<std::uint64_t>();
        state.counters.staleEvents = c.at("stale_events").get<std::uint64_t>();
        state.counters.cellCrossings = c.at("cell_crossings").get<std::uint64_t>();
        state.counters.resorts = c.at("resorts").get<std::uint64_t>();
        state.counters.maxOverlap = c.at("max_overlap").get<double>();
    } catch (const std::exception& e) {
        throw std::runtime_error(sidecar.string() + ": not a relaxed state's record (" + e.what() +
                                 "); grainreel relax writes it beside the state");
    }
    if (state.preparationHash != expectedHash)
        throw std::runtime_error(file.string() + " is the relaxed state of another preparation (hash " +
                                 hashText(state.preparationHash) + ", this scene's is " + hashText(expectedHash) +
                                 "): particles, lattice, start, container, gravity, relax, engine or seed differ");
    std::istringstream in(readFile(file));
    std::string line;
    int lineNumber = 1;
    if (!std::getline(in, line) || line.substr(0, line.find_last_not_of("\r") + 1) != kColumns)
        throw std::runtime_error(file.string() + ":1: expected the header " + std::string(kColumns));
    while (std::getline(in, line)) {
        ++lineNumber;
        if (line.empty()) continue;
        double v[8];
        const char* at = line.data();
        const char* end = line.data() + line.size();
        for (int c = 0; c < 8; ++c) {
            const auto [next, ec] = std::from_chars(at, end, v[c]);
            if (ec != std::errc() || (c < 7 && (next == end || *next != ',')))
                throw std::runtime_error(file.string() + ":" + std::to_string(lineNumber) + ": not a row of " +
                                         kColumns);
            at = next + 1;
        }
        if (v[0] != static_cast<double>(state.particles.size() + 1))
            throw std::runtime_error(file.string() + ":" + std::to_string(lineNumber) + ": id " + std::to_string(v[0]) +
                                     " out of order (expected " + std::to_string(state.particles.size() + 1) + ")");
        sim::ParticleState p;
        p.position = sim::Vec2(v[1], v[2]);
        p.velocity = sim::Vec2(v[3], v[4]);
        p.omega = v[5];
        p.diameter = v[6];
        p.mass = v[7];
        state.particles.push_back(p);
    }
    if (state.particles.size() != j.value("particles", std::size_t(0)))
        throw std::runtime_error(file.string() + ": " + std::to_string(state.particles.size()) +
                                 " rows, its record says " + std::to_string(j.value("particles", std::size_t(0))));
    return state;
}

}  // namespace grainreel::app
