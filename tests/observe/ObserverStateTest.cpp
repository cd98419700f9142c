// Observer checkpoints: an observer fed half a run, written, read into a fresh one and fed the
// rest gives exactly what one fed the whole run gives.
#include "observe/CollisionWindow.hpp"
#include "observe/Cracks.hpp"
#include "observe/Profiles.hpp"
#include "observe/TimeSeries.hpp"
#include "sim/BinaryState.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <random>
#include <sstream>

using namespace grainreel;
using sim::Vec2;

namespace {

/// Writes `from` and reads the bytes into `into`.
template <class Observer>
void carryOver(const Observer& from, Observer& into) {
    std::stringstream bytes;
    sim::StateWriter out(bytes);
    from.writeState(out);
    sim::StateReader in(bytes);
    into.readState(in);
}

/// Collisions at increasing times among n particles, a quarter of them with a wall, from a
/// fixed seed: numbers with every bit in use, as an engine's are.
std::vector<sim::CollisionEvent> syntheticCollisions(int n, int count, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<int> pick(0, n - 1);
    std::vector<sim::CollisionEvent> events;
    double t = 0.0;
    for (int k = 0; k < count; ++k) {
        t += 0.01 * unit(rng);
        sim::CollisionEvent e{};
        e.time = t;
        e.particle = pick(rng);
        const bool wall = unit(rng) < 0.25;
        e.partner = wall ? -1 : (e.particle + 1 + pick(rng) % (n - 1)) % n;
        e.wall = static_cast<sim::Side>(k % 4);
        const double angle = 6.28 * unit(rng);
        e.normal = Vec2(std::cos(angle), std::sin(angle));
        e.impulse = (0.5 + unit(rng)) * e.normal + 0.1 * (unit(rng) - 0.5) * Vec2(-e.normal.y(), e.normal.x());
        e.normalImpulse = e.normal.dot(e.impulse);
        e.contactDistance = 1.0 - 0.01 * unit(rng);
        e.translationalEnergyChange = -0.1 * unit(rng);
        e.energyChange = e.translationalEnergyChange - 0.01 * unit(rng);
        events.push_back(e);
    }
    return events;
}

sim::ParticleState disc(double x, double z, double vx, double vz) {
    sim::ParticleState p;
    p.position = Vec2(x, z);
    p.velocity = Vec2(vx, vz);
    p.diameter = 1.0;
    p.mass = 1.0 + 0.1 * x;
    return p;
}

/// A few discs flying in a walled box with gravity: positions and velocities change between
/// samples. The observers under test are not attached; they get synthetic collisions.
sim::Engine smallBox(int n) {
    sim::EngineConfig c;
    c.boundaries.width = 20.0;
    c.boundaries.height = 40.0;
    for (sim::Wall& wall : c.boundaries.walls) wall = sim::Wall{true, sim::Material{0.9, 0.0, -1.0}};
    c.gravity = Vec2(0.0, -1.0);
    c.particleMaterial = sim::Material{0.9, 0.0, -1.0};
    std::vector<sim::ParticleState> ps;
    for (int k = 0; k < n; ++k)
        ps.push_back(disc(1.0 + 2.0 * (k % 9), 1.0 + 2.0 * (k / 9), 0.3 * (k % 5) - 0.6, 0.1 * k));
    return sim::Engine(c, ps, 0.0);
}

TEST(ObserverState, CollisionWindowContinuesExactly) {
    const int n = 12;
    const auto events = syntheticCollisions(n, 400, 1);
    observe::CollisionWindow whole(n, 0.3), first(n, 0.3), second(n, 0.3);
    observe::CollisionWindow* split = &first;
    for (std::size_t k = 0; k < events.size(); ++k) {
        if (k == 217) {
            carryOver(first, second);
            split = &second;
        }
        whole.onCollision(events[k]);
        split->onCollision(events[k]);
        if (k % 7 == 0) {
            ASSERT_EQ(whole.countsAt(events[k].time), split->countsAt(events[k].time)) << k;
        }
    }
    EXPECT_EQ(whole.countsAt(events.back().time + 0.1), second.countsAt(events.back().time + 0.1));
}

TEST(ObserverState, VelocityChangeWindowContinuesExactly) {
    const int n = 12;
    std::vector<double> masses;
    for (int k = 0; k < n; ++k) masses.push_back(1.0 + 0.37 * k);
    const auto events = syntheticCollisions(n, 400, 2);
    observe::VelocityChangeWindow whole(masses, 0.3), first(masses, 0.3), second(masses, 0.3);
    observe::VelocityChangeWindow* split = &first;
    for (std::size_t k = 0; k < events.size(); ++k) {
        if (k == 150) {
            carryOver(first, second);
            split = &second;
        }
        whole.onCollision(events[k]);
        split->onCollision(events[k]);
        if (k % 5 == 0) {
            ASSERT_EQ(whole.changesAt(events[k].time), split->changesAt(events[k].time)) << k;
        }
    }
    EXPECT_EQ(whole.changesAt(events.back().time + 0.2), second.changesAt(events.back().time + 0.2));
}

TEST(ObserverState, TimeSeriesRecorderContinuesExactly) {
    // The text of the whole run is the first recorder's text followed by the restored one's:
    // no second header, and the columns of the walls present at the start even after the
    // bottom went away.
    sim::Engine engine = smallBox(20);
    const auto events = syntheticCollisions(20, 300, 3);
    std::ostringstream wholeText, firstText, secondText;
    observe::TimeSeriesRecorder whole(engine, wholeText, 0.0), first(engine, firstText, 0.0);
    std::optional<observe::TimeSeriesRecorder> second;
    observe::TimeSeriesRecorder* split = &first;
    std::size_t next = 0;
    for (int step = 1; step <= 10; ++step) {
        const double t = 0.3 * step;
        engine.runUntil(t);
        for (; next < events.size() && events[next].time <= t; ++next) {
            if (step == 4 && !second && events[next].time > t - 0.15) {
                // In the middle of an interval, its sums half made.
                engine.setWallPresent(sim::Side::Bottom, false);
                second.emplace(engine, secondText, 0.0, false);
                carryOver(first, *second);
                split = &*second;
            }
            whole.onCollision(events[next]);
            split->onCollision(events[next]);
        }
        whole.sample();
        split->sample();
    }
    ASSERT_TRUE(second.has_value());
    const std::string text = wholeText.str();
    EXPECT_EQ(text, firstText.str() + secondText.str());
    EXPECT_NE(text.find("wall_bottom_normal"), std::string::npos);
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 11);  // the header and ten rows
}

void expectSameBins(const std::vector<observe::ProfileBin>& a, const std::vector<observe::ProfileBin>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].zLow, b[k].zLow);
        EXPECT_EQ(a[k].value, b[k].value);
        EXPECT_EQ(a[k].particles, b[k].particles);
    }
}

TEST(ObserverState, NormalImpulseProfilesContinueExactly) {
    sim::Engine engine = smallBox(30);
    const auto events = syntheticCollisions(30, 600, 4);
    const std::vector<double> times{0.5, 1.0, 1.05, 2.5};
    observe::NormalImpulseProfiles whole(engine, times, 0.4, 0.7), first(engine, times, 0.4, 0.7),
        second(engine, times, 0.4, 0.7);
    observe::NormalImpulseProfiles* split = &first;
    for (std::size_t k = 0; k < events.size(); ++k) {
        engine.runUntil(events[k].time);  // positions at the collision's instant
        if (k == 190) {                   // inside the windows of 1.0 and 1.05
            carryOver(first, second);
            split = &second;
        }
        whole.onCollision(events[k]);
        split->onCollision(events[k]);
    }
    for (std::size_t k = 0; k < times.size(); ++k) {
        EXPECT_FALSE(whole.particlePressure(k).empty());
        expectSameBins(whole.particlePressure(k), second.particlePressure(k));
        expectSameBins(whole.wallPressure(k, sim::Side::Left), second.wallPressure(k, sim::Side::Left));
        expectSameBins(whole.wallPressure(k, sim::Side::Right), second.wallPressure(k, sim::Side::Right));
    }
}

/// A square packing of unit discs, 20 columns by 30 rows, in a box 20 wide.
std::vector<observe::Disc> packing() {
    std::vector<observe::Disc> discs;
    for (int r = 0; r < 30; ++r)
        for (int c = 0; c < 20; ++c) discs.push_back({c + 0.5, r + 0.5, 1.0});
    return discs;
}

TEST(ObserverState, CrackAndBurstTrackersContinueExactly) {
    // Frames of a pile in which a band of many collisions comes and goes and cracks open
    // above it and close again; the trackers are carried over in the middle of the burst and
    // while a crack is open.
    const std::vector<observe::Disc> base = packing();
    const int n = static_cast<int>(base.size());
    const auto frame = [&](int step, std::vector<observe::Disc>& discs, std::vector<double>& nc) {
        discs = base;
        nc.assign(n, 1.0 + (step % 3));
        const int band = 8 + step % 5;
        for (int i = 0; i < n; ++i) {
            const int row = i / 20;
            if (step % 4 != 3 && (row == band || row == band + 1)) nc[i] = 30.0 + step;
            if (step >= 2 && row >= band + 3) discs[i].z += (step % 6 == 5) ? 0.0 : 1.5 + 0.1 * step;
            if (step == 1 && i == 21) nc[i] = 25.0;  // an early spike of one particle
        }
    };
    observe::CrackTrackerConfig config;
    config.maxCountChange = 30;
    config.maxMissedFrames = 1;
    observe::CrackTracker wholeCracks(config), firstCracks(config), secondCracks(config);
    observe::BurstTracker wholeBursts(n), firstBursts(n), secondBursts(n);
    observe::CrackTracker* cracks = &firstCracks;
    observe::BurstTracker* bursts = &firstBursts;
    // The same without the history, its rows written frame by frame (as the app does).
    observe::CrackTrackerConfig streaming = config;
    streaming.keepHistory = false;
    observe::CrackTracker firstStreamed(streaming), secondStreamed(streaming);
    observe::CrackTracker* streamed = &firstStreamed;
    std::ostringstream streamedCsv;
    observe::CrackTracker::writeCsvHeader(streamedCsv);
    std::vector<observe::Disc> discs;
    std::vector<double> nc;
    for (int step = 0; step < 16; ++step) {
        if (step == 7) {
            carryOver(firstCracks, secondCracks);
            carryOver(firstBursts, secondBursts);
            carryOver(firstStreamed, secondStreamed);
            cracks = &secondCracks;
            bursts = &secondBursts;
            streamed = &secondStreamed;
        }
        const double t = 0.25 * step;
        frame(step, discs, nc);
        const auto found = observe::detectCracks(discs, 20.0);
        EXPECT_EQ(wholeCracks.update(t, found), cracks->update(t, found)) << step;
        streamed->update(t, found);
        streamed->writeLastFrame(streamedCsv);
        if (step % 5 == 4) {
            wholeBursts.sample(t, nc);
            bursts->sample(t, nc);
        } else {
            const auto a = wholeBursts.sample(t, discs, nc, 20.0);
            const auto b = bursts->sample(t, discs, nc, 20.0);
            ASSERT_EQ(a.size(), b.size()) << step;
        }
    }
    std::ostringstream wholeCsv, secondCsv, wholeSummary, secondSummary;
    wholeCracks.writeCsv(wholeCsv);
    secondCracks.writeCsv(secondCsv);
    wholeCracks.writeSummary(wholeSummary);
    secondCracks.writeSummary(secondSummary);
    EXPECT_EQ(wholeCsv.str(), secondCsv.str());
    EXPECT_EQ(wholeCsv.str(), streamedCsv.str());
    EXPECT_EQ(wholeSummary.str(), secondSummary.str());
    ASSERT_GT(wholeCracks.cracks().size(), 1u);
    ASSERT_GT(wholeBursts.arches().size(), 3u);
    ASSERT_EQ(wholeBursts.arches().size(), secondBursts.arches().size());
    for (std::size_t k = 0; k < wholeBursts.arches().size(); ++k) {
        EXPECT_EQ(wholeBursts.arches()[k].time, secondBursts.arches()[k].time);
        EXPECT_EQ(wholeBursts.arches()[k].arch.members, secondBursts.arches()[k].arch.members);
        EXPECT_EQ(wholeBursts.arches()[k].arch.meanCollisions, secondBursts.arches()[k].arch.meanCollisions);
    }
    for (int i = 0; i < n; i += 7) {
        EXPECT_EQ(wholeBursts.firstExceeded(i), secondBursts.firstExceeded(i)) << i;
        for (double t : {0.5, 1.6, 2.75, 3.5}) EXPECT_EQ(wholeBursts.onsetAt(i, t), secondBursts.onsetAt(i, t)) << i;
    }
    // What origin() asks for: the members' episodes at their arch's time.
    for (const observe::ArchRecord& r : wholeBursts.arches())
        for (int p : r.arch.members) EXPECT_EQ(wholeBursts.onsetAt(p, r.time), secondBursts.onsetAt(p, r.time)) << p;
    int origins = 0;
    for (const observe::TrackedCrack& crack : wholeCracks.cracks()) {
        const auto a = wholeBursts.originOf(crack), b = secondBursts.originOf(crack);
        ASSERT_EQ(a.has_value(), b.has_value());
        if (!a) continue;
        ++origins;
        EXPECT_EQ(a->particle, b->particle);
        EXPECT_EQ(a->onset, b->onset);
        EXPECT_EQ(a->archTime, b->archTime);
    }
    EXPECT_GT(origins, 0);
    // Both write the same bytes too.
    std::stringstream a, b;
    sim::StateWriter outA(a), outB(b);
    wholeBursts.writeState(outA);
    secondBursts.writeState(outB);
    wholeCracks.writeState(outA);
    secondCracks.writeState(outB);
    EXPECT_EQ(a.str(), b.str());
}

TEST(ObserverState, AnotherObserversStreamOrSizeIsRefused) {
    observe::CollisionWindow window(5, 1.0), larger(6, 1.0);
    observe::VelocityChangeWindow dv(std::vector<double>(5, 1.0), 1.0);
    std::stringstream bytes;
    sim::StateWriter out(bytes);
    window.writeState(out);
    const std::string saved = bytes.str();
    {
        std::istringstream in(saved);
        sim::StateReader reader(in);
        EXPECT_THROW(dv.readState(reader), std::runtime_error);
    }
    {
        std::istringstream in(saved);
        sim::StateReader reader(in);
        EXPECT_THROW(larger.readState(reader), std::runtime_error);
    }
    for (std::size_t size = 0; size < saved.size(); ++size) {
        std::istringstream in(saved.substr(0, size));
        sim::StateReader reader(in);
        EXPECT_THROW(window.readState(reader), std::runtime_error) << size;
    }
}

}  // namespace
