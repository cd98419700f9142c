// The signal watcher thread (app::Interrupts) against a running engine: SIGTERM, taken by the
// watcher, stops the engine at its current event through the atomic stop request, and the
// wall-clock alarm fires the same stop action. Label `threads` (run under ThreadSanitizer).

#include "app/Interrupts.hpp"
#include "sim/ElasticGas.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

#include <unistd.h>

namespace grainreel::app {
namespace {

TEST(Interrupts, SigtermFromAnotherThreadStopsARunningEngineAtAnEvent) {
    Interrupts interrupts;  // before any other thread: every later one inherits the block
    sim::Engine gas = sim::makeBenchGas<sim::LadderQueue>(400);
    interrupts.setStopAction([&gas] { gas.requestStop(); });
    std::thread sender([] {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        ::kill(::getpid(), SIGTERM);
    });
    // Far longer than the 50 ms before the signal: only the stop ends it.
    const sim::RunStatus status = gas.runUntil(1e9);
    sender.join();
    EXPECT_EQ(status, sim::RunStatus::Stopped);
    EXPECT_EQ(interrupts.signal(), SIGTERM);
    EXPECT_LT(gas.now(), 1e9);
    EXPECT_GT(gas.counters().collisions, 0u);
}

TEST(Interrupts, WallClockAlarmCallsTheStopActionUntilTaken) {
    Interrupts interrupts;
    std::atomic<int> calls{0};
    interrupts.setStopAction([&calls] { ++calls; });
    interrupts.setAlarm(std::chrono::milliseconds(20));
    for (int k = 0; k < 500 && calls.load() == 0; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_GE(calls.load(), 1);
    EXPECT_TRUE(interrupts.alarmDue());
    interrupts.takeAlarm();
    EXPECT_EQ(interrupts.signal(), 0);  // an alarm is not a signal
}

}  // namespace
}  // namespace grainreel::app
