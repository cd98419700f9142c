// The render thread (app::PictureWriter) against the thread that feeds it: frames in order through
// the bounded queue, movie parts cut while frames are still queued, PNG frames kept at each cut,
// and a render-thread error surfacing in the feeding thread. Label `threads`: the tier that
// scripts/test-sanitizers.sh runs under ThreadSanitizer.

#include "app/run/Pictures.hpp"
#include "common/TempDir.hpp"
#include "render/VideoEncoder.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::app {
namespace {

namespace fs = std::filesystem;

/// Frame k: a disc whose position says k, so that frames differ.
render::Frame numbered(int k) {
    render::Frame f;
    f.width = 64;
    f.height = 48;
    f.view = {0.0, 0.0, 1.0, 1.0};
    f.discs.push_back({{0.1 + 0.02 * (k % 40), 0.5}, 0.08, {200, 40, 40, 255}});
    return f;
}

long pngFilesIn(const fs::path& dir) {
    long n = 0;
    if (fs::exists(dir))
        for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    return n;
}

TEST(PictureWriter, MovieCutIntoPartsWhileFramesAreQueuedKeepsEveryFrameOnceInOrder) {
    test::TempDir temp("grainreel-picture-writer");
    PictureTarget movie;
    movie.kind = PictureTarget::Kind::Movie;
    movie.path = temp.path() / "movie.mp4";
    movie.framesDir = temp.path() / "frames";
    movie.keptFramesDir = temp.path() / "kept";
    fs::create_directories(movie.framesDir);
    PictureTarget still;
    still.path = temp.path() / "still.png";
    std::vector<fs::path> parts;
    {
        PictureWriter writer({}, {movie, still});
        // Three parts of 20 frames and a tail of 15, each cut queued right behind its frames.
        for (int k = 0; k < 75; ++k) {
            writer.submit(0, numbered(k));
            if (k % 20 == 19) {
                parts.push_back(temp.path() / ("part" + std::to_string(k / 20) + ".mp4"));
                writer.cut({{0, parts.back()}});
            }
        }
        writer.submit(1, numbered(3));
        writer.finish();
        EXPECT_EQ(writer.framesRendered(), 76);
    }
    ASSERT_EQ(parts.size(), 3u);
    for (const fs::path& part : parts) EXPECT_EQ(render::probeVideo(part.string()).frames, 20) << part;
    EXPECT_EQ(render::probeVideo(movie.path.string()).frames, 15);
    // The frames before the last cut were moved where a killed run leaves them; the rest stayed.
    EXPECT_EQ(pngFilesIn(movie.keptFramesDir), 60);
    EXPECT_EQ(pngFilesIn(movie.framesDir), 15);
    EXPECT_TRUE(fs::exists(movie.keptFramesDir / "000059.png"));
    EXPECT_TRUE(fs::exists(movie.framesDir / "000060.png"));
    EXPECT_TRUE(fs::exists(still.path));
}

TEST(PictureWriter, RenderThreadErrorSurfacesInTheFeedingThreadNamingTheFile) {
    test::TempDir temp("grainreel-picture-writer");
    PictureTarget still;
    still.path = temp.path() / "missing-folder" / "still.png";
    PictureWriter writer({}, {still});
    writer.submit(0, numbered(0));
    try {
        // The error comes at a later submit or at finish, whichever sees it first.
        for (int k = 1; k < 64; ++k) writer.submit(0, numbered(k));
        writer.finish();
        FAIL() << "no error for an unwritable picture";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("still.png"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace grainreel::app
