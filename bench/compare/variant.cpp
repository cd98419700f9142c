// One build of the engine for compare.sh: compiled once per side with -Dgrainreel=grainreel_<TAG>
// and -DTAG=<TAG>, so two versions of the engine link into one process. The gas is the bench's
// (sim/ElasticGas.hpp), as each revision defines it.
#include "sim/ElasticGas.hpp"

#include <ctime>

#define GRAINREEL_CAT2(a, b) a##b
#define GRAINREEL_CAT(a, b) GRAINREEL_CAT2(a, b)
#define SIDE(name) GRAINREEL_CAT(name, TAG)

using namespace grainreel;

namespace {

double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Gas {
    sim::Engine engine;
    double step = 0.01;  ///< simulated time per runUntil, adapted to the collision rate
};

}  // namespace

void* SIDE(makeGas_)(int n) { return new Gas{sim::makeBenchGas<sim::LadderQueue>(n)}; }

/// Runs `collisions` more collisions; returns the CPU seconds they took.
double SIDE(runGas_)(void* handle, double collisions) {
    Gas& gas = *static_cast<Gas*>(handle);
    const double began = cpuSeconds();
    sim::runCollisions(gas.engine, collisions, gas.step);
    return cpuSeconds() - began;
}

/// A digest of the state, to check that both sides ran the same trajectory.
double SIDE(digestGas_)(void* handle) {
    const sim::Engine& e = static_cast<Gas*>(handle)->engine;
    double h = double(e.counters().collisions);
    for (int k = 0; k < e.size(); ++k) h += e.position(k).x() * (k % 7 + 1) + e.velocity(k).y() * (k % 5 + 1);
    return h;
}

void SIDE(freeGas_)(void* handle) { delete static_cast<Gas*>(handle); }
