// GRAINREEL_CHECK where checks are on (debug and sanitizer builds): a failed invariant aborts
// naming the condition, the message and the place; a holding one does nothing.
#ifndef GRAINREEL_CHECKS
#define GRAINREEL_CHECKS
#endif
#include "sim/Check.hpp"

#include <gtest/gtest.h>

namespace grainreel {
namespace {

TEST(Check, HoldingInvariantDoesNothing) {
    int evaluated = 0;
    GRAINREEL_CHECK(++evaluated == 1, "evaluated once");
    EXPECT_EQ(evaluated, 1);
}

TEST(CheckDeathTest, FailedInvariantAbortsNamingConditionMessageAndPlace) {
    const int cells = 3;
    EXPECT_DEATH(GRAINREEL_CHECK(cells == 4, "a block per cell"),
                 "CheckTest.cpp:[0-9]+: internal check failed: cells == 4 \\(a block per cell\\)");
}

}  // namespace
}  // namespace grainreel
