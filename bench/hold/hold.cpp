// The ladder queue alone, in a hold model: pop the earliest leaf and refile it an exponential
// time later (mean 1, so a leaf waits about N events), with the stamps in 64-byte records and
// the entries the queue lists next fetched ahead, as the engine does. Prints ns per event.
//
//   bench/hold/hold.sh N [EVENTS]
#include "sim/LadderQueue.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

using namespace grainreel::sim;

namespace {
struct alignas(64) Record {  // the size of the engine's Extra, which holds its stamp
    double payload[7];
    std::uint32_t stamp = 0;
    std::uint32_t spare = 0;
};
}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: hold N [EVENTS]\n");
        return 2;
    }
    const int n = std::atoi(argv[1]);
    const double events = argc > 2 ? std::atof(argv[2]) : 2e7;
    LargeVector<Record> records(n);
    LadderQueue queue(n);
    queue.keepStampsAt(&records[0].stamp, sizeof(Record), n);
    std::mt19937_64 random(1);
    std::exponential_distribution<double> wait(1.0);
    queue.assignAll([&](int) { return wait(random); });
    const auto run = [&](double count) {
        for (double k = 0; k < count; ++k) {
            for (int ahead = 0; ahead < 2; ++ahead)
                if (const int leaf = queue.nextUpcoming(LadderQueue::kUpcomingHorizon); leaf >= 0)
                    __builtin_prefetch(&records[leaf]);
            const int leaf = queue.minLeaf();
            queue.update(leaf, queue.minTime() + wait(random));
        }
    };
    run(10.0 * n);  // warm-up: the initial times forgotten
    const auto began = std::chrono::steady_clock::now();
    run(events);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    std::printf("N = %d: %.1f ns per event (%.3g events)\n", n, 1e9 * seconds / events, events);
}
