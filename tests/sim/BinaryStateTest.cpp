// The checkpoint streams: values come back as written, and a short or corrupt stream says what
// it was reading instead of reading past its end or allocating what it never held.
#include "sim/BinaryState.hpp"
#include "sim/HugePages.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>

using namespace grainreel::sim;
using namespace std::string_literals;

namespace {

/// The message of the runtime_error that f throws, or "" if it throws none.
template <class F>
std::string errorOf(F f) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

TEST(BinaryState, ValuesComeBackAsWritten) {
    std::stringstream bytes;
    StateWriter out(bytes);
    out.putTag("TEST");
    out.put(std::int32_t(-7));
    out.put(-0.0);
    out.put(std::numeric_limits<double>::denorm_min());
    out.put(kInfinity);
    out.put(true);
    out.put(Vec2(1.5, -2.25));
    out.putVector(std::vector<double>{1.0, 2.0, 3.0});
    out.putVector(LargeVector<std::int32_t>{4, 5});
    out.putVector(std::vector<Vec2>{Vec2(1.0, 2.0)});
    out.putVector(std::vector<double>{});
    out.putString("n\0ul"s);
    StateReader in(bytes);
    in.expectTag("TEST");
    EXPECT_EQ(in.get<std::int32_t>("int"), -7);
    const double negativeZero = in.get<double>("zero");
    EXPECT_TRUE(negativeZero == 0.0 && std::signbit(negativeZero));
    EXPECT_EQ(in.get<double>("denormal"), std::numeric_limits<double>::denorm_min());
    EXPECT_EQ(in.get<double>("infinity"), kInfinity);
    EXPECT_TRUE(in.get<bool>("flag"));
    EXPECT_EQ(in.get<Vec2>("vector"), Vec2(1.5, -2.25));
    EXPECT_EQ(in.getVector<double>("doubles"), (std::vector<double>{1.0, 2.0, 3.0}));
    EXPECT_EQ((in.getVector<std::int32_t, HugePageAllocator<std::int32_t>>("ints", 2)),
              (LargeVector<std::int32_t>{4, 5}));
    EXPECT_EQ(in.getVector<Vec2>("vectors"), (std::vector<Vec2>{Vec2(1.0, 2.0)}));
    EXPECT_TRUE(in.getVector<double>("empty").empty());
    EXPECT_EQ(in.getString("text"), "n\0ul"s);
    EXPECT_EQ(errorOf([&] { in.get<char>("the end"); }), "checkpoint: truncated or corrupt (the end)");
}

TEST(BinaryState, ATruncatedStreamNamesWhatWasBeingRead) {
    std::stringstream bytes;
    StateWriter out(bytes);
    out.putVector(std::vector<double>{1.0, 2.0, 3.0});
    const std::string whole = bytes.str();
    for (std::size_t size = 0; size < whole.size(); ++size) {
        std::istringstream cut(whole.substr(0, size));
        StateReader in(cut);
        EXPECT_EQ(errorOf([&] { in.getVector<double>("the weights"); }),
                  "checkpoint: truncated or corrupt (the weights)")
            << size;
    }
}

TEST(BinaryState, LengthsAreCheckedBeforeAnythingIsAllocated) {
    const auto withLength = [](std::uint64_t length) {
        auto bytes = std::make_shared<std::stringstream>();
        StateWriter out(*bytes);
        out.put(length);
        out.put(1.0);
        return bytes;
    };
    {
        auto bytes = withLength(std::uint64_t(1) << 62);
        StateReader in(*bytes);
        EXPECT_NE(errorOf([&] { in.getVector<double>("x"); }).find("(x: absurd length"), std::string::npos);
    }
    {
        // Plausible but beyond the stream: read in chunks, so it fails at the end of the bytes
        // without asking for 8 GB first.
        auto bytes = withLength(std::uint64_t(1) << 30);
        StateReader in(*bytes);
        EXPECT_EQ(errorOf([&] { in.getVector<double>("x"); }), "checkpoint: truncated or corrupt (x)");
    }
    {
        auto bytes = withLength(std::uint64_t(1) << 33);
        StateReader in(*bytes);
        EXPECT_EQ(errorOf([&] { in.getString("s"); }), "checkpoint: truncated or corrupt (s)");
    }
    {
        auto bytes = withLength(3);
        StateReader in(*bytes);
        EXPECT_EQ(errorOf([&] { in.getVector<double>("x", 2); }),
                  "checkpoint: truncated or corrupt (x: 3 entries where 2 were expected)");
    }
}

TEST(BinaryState, AWrongTagOrFlagIsNamed) {
    std::stringstream bytes;
    StateWriter out(bytes);
    out.putTag("ENGN");
    out.put(std::uint8_t(2));
    StateReader in(bytes);
    EXPECT_EQ(errorOf([&] { in.expectTag("CWIN"); }),
              "checkpoint: expected section CWIN, found 'ENGN' (not a checkpoint of this kind, or corrupt)");
    EXPECT_EQ(errorOf([&] { in.get<bool>("flag"); }), "checkpoint: truncated or corrupt (flag)");
}

TEST(BinaryState, TheDigestIsTheFnv1aOfTheBytes) {
    DigestBuffer buffer;
    std::ostream stream(&buffer);
    stream << "a";
    EXPECT_EQ(buffer.digest(), 0xaf63dc4c8601ec8cull);  // FNV-1a 64 of "a", from its specification
}

}  // namespace
