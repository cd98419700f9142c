// Movies: encode synthetic frames through VideoEncoder, read them back through probeVideo (and,
// for the colour check, a direct libavcodec decode). Each test works in its own temporary folder.
#include "common/TempDir.hpp"
#include "render/ImageCompare.hpp"
#include "render/VideoEncoder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

// The library links libav privately; its headers lie on the system include path on Debian, so
// the colour check and the swscale timing use them directly where they can be found.
#if __has_include(<libswscale/swscale.h>) && __has_include(<libavformat/avformat.h>)
#define GRAINREEL_TEST_HAS_LIBAV 1
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/frame.h>
#include <libswscale/swscale.h>
}
#endif

using namespace grainreel::render;
namespace fs = std::filesystem;

namespace {

using grainreel::test::TempDir;

bool hasLibx264(const std::string& file) {
    // Which encoder the build picks is only known by opening one.
    VideoEncoder probe(file, 16, 16);
    return probe.codecName() == "libx264";
}

/// A moving horizontal gradient with a bright square travelling across it.
Image movingSquare(int w, int h, int t) {
    Image img(w, h);
    const int side = std::max(4, std::min(w, h) / 4);
    const int sx = (t * 3) % std::max(1, w - side), sy = (t * 2) % std::max(1, h - side);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool in = x >= sx && x < sx + side && y >= sy && y < sy + side;
            const auto g = std::uint8_t((x * 255) / std::max(1, w - 1));
            img.set(x, y, in ? Rgba{250, 240, 40, 255} : Rgba{g, std::uint8_t((y + t) & 255), 90, 255});
        }
    return img;
}

/// Textured frames (moving noise over a gradient), so the bit rate clearly depends on crf.
Image noisy(int w, int h, int t, std::mt19937& rng) {
    Image img = movingSquare(w, h, t);
    std::uniform_int_distribution<int> noise(-40, 40);
    for (auto& p : img.pixels) p = std::uint8_t(std::clamp(int(p) + noise(rng), 0, 255));
    for (int k = 3; k < int(img.pixels.size()); k += 4) img.pixels[k] = 255;
    return img;
}

long vmRssKiB() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
    return -1;
}

}  // namespace

TEST(VideoEncoder, SyntheticMovieProbesBackWithFramesSizeCodecAndFps) {
    TempDir dir;
    const std::string file = dir.file("square.mp4");
    std::string codec;
    {
        VideoOptions o;
        o.fps = 30;
        VideoEncoder enc(file, 160, 120, o);
        codec = enc.codecName();
        for (int t = 0; t < 40; ++t) enc.addFrame(movingSquare(160, 120, t));
        EXPECT_EQ(enc.framesWritten(), 40);
        enc.finish();
    }
    ASSERT_TRUE(fs::exists(file));
    const VideoInfo info = probeVideo(file);
    EXPECT_EQ(info.frames, 40);
    EXPECT_EQ(info.width, 160);
    EXPECT_EQ(info.height, 120);
    EXPECT_NEAR(info.fps, 30.0, 1e-6);
    if (codec == "libx264" || codec == "libopenh264") {
        EXPECT_EQ(info.codec, "h264");
    } else if (codec == "mpeg4") {
        EXPECT_EQ(info.codec, "mpeg4");
    }
    EXPECT_EQ(info.pixelFormat, "yuv420p");
    EXPECT_EQ(info.colorSpace, "bt709");
    EXPECT_EQ(info.colorPrimaries, "bt709");
    EXPECT_EQ(info.colorTransfer, "bt709");
    EXPECT_EQ(info.colorRange, "tv");
    std::printf("[ encoder  ] %s\n", codec.c_str());
}

TEST(VideoEncoder, BuildHasLibx264) {
    TempDir dir;
    // Not a failure of the encoder (it falls back), but the project expects libx264 on Debian.
    if (!hasLibx264(dir.file("probe.mp4"))) GTEST_SKIP() << "libx264 missing: fallback encoder in use";
    SUCCEED();
}

TEST(VideoEncoder, OddSizeIsPaddedToEven) {
    TempDir dir;
    const std::string file = dir.file("odd.mp4");
    {
        VideoEncoder enc(file, 161, 121);
        for (int t = 0; t < 10; ++t) enc.addFrame(movingSquare(161, 121, t));
        enc.finish();
    }
    const VideoInfo info = probeVideo(file);
    EXPECT_EQ(info.width, 162);
    EXPECT_EQ(info.height, 122);
    EXPECT_EQ(info.frames, 10);
}

TEST(VideoEncoder, OddWidthOnlyAndOddHeightOnly) {
    TempDir dir;
    for (const auto& [w, h] : {std::pair{33, 20}, std::pair{20, 33}, std::pair{1, 1}}) {
        const std::string file = dir.file("o" + std::to_string(w) + "x" + std::to_string(h) + ".mp4");
        {
            VideoEncoder enc(file, w, h);
            for (int t = 0; t < 3; ++t) enc.addFrame(movingSquare(w, h, t));
            enc.finish();
        }
        const VideoInfo info = probeVideo(file);
        EXPECT_EQ(info.width, w + (w & 1)) << file;
        EXPECT_EQ(info.height, h + (h & 1)) << file;
        EXPECT_EQ(info.frames, 3) << file;
    }
}

TEST(VideoEncoder, NoTemporaryFilesRemainAfterFinish) {
    TempDir dir;
    const std::string file = dir.file("clean.mp4");
    {
        VideoEncoder enc(file, 64, 48);
        for (int t = 0; t < 5; ++t) enc.addFrame(movingSquare(64, 48, t));
        // While encoding, only the hidden temporary file exists.
        const auto during = dir.entries();
        ASSERT_EQ(during.size(), 1u);
        EXPECT_EQ(during[0].rfind(".clean.mp4.tmp-", 0), 0u) << during[0];
        enc.finish();
        enc.finish();  // a second finish is a no-op
    }
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"clean.mp4"});
    EXPECT_GT(fs::file_size(file), 0u);
}

TEST(VideoEncoder, FinishReplacesAnExistingFile) {
    TempDir dir;
    const std::string file = dir.file("again.mp4");
    { std::ofstream(file) << "old contents"; }
    {
        VideoEncoder enc(file, 32, 32);
        enc.addFrame(movingSquare(32, 32, 0));
        enc.finish();
    }
    EXPECT_EQ(probeVideo(file).frames, 1);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"again.mp4"});
}

TEST(VideoEncoder, DestroyedWithoutFinishLeavesNoFile) {
    TempDir dir;
    const std::string file = dir.file("abandoned.mp4");
    {
        VideoEncoder enc(file, 64, 48);
        for (int t = 0; t < 5; ++t) enc.addFrame(movingSquare(64, 48, t));
    }
    EXPECT_FALSE(fs::exists(file));
    EXPECT_TRUE(dir.entries().empty());
    {
        VideoEncoder enc(file, 64, 48);  // not even a frame
    }
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, ExceptionDuringRenderingLeavesNoFile) {
    TempDir dir;
    const std::string file = dir.file("thrown.mp4");
    EXPECT_THROW(
        {
            VideoEncoder enc(file, 64, 48);
            enc.addFrame(movingSquare(64, 48, 0));
            throw std::runtime_error("renderer failed");
        },
        std::runtime_error);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, NonexistentFolderThrowsNamingThePath) {
    TempDir dir;
    const std::string file = (dir.path() / "no" / "such" / "folder" / "movie.mp4").string();
    try {
        VideoEncoder enc(file, 64, 48);
        FAIL() << "expected std::runtime_error";
    } catch (const std::runtime_error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(file), std::string::npos) << what;
        EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
    }
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, WrongFrameSizeThrowsInvalidArgument) {
    TempDir dir;
    VideoEncoder enc(dir.file("size.mp4"), 64, 48);
    EXPECT_THROW(enc.addFrame(Image(48, 64)), std::invalid_argument);
    EXPECT_THROW(enc.addFrame(Image(64, 49)), std::invalid_argument);
    Image bad(64, 48);
    bad.pixels.resize(10);
    EXPECT_THROW(enc.addFrame(bad), std::invalid_argument);
    EXPECT_EQ(enc.framesWritten(), 0);
    // The encoder stays usable after a rejected frame.
    enc.addFrame(Image(64, 48, Rgba{10, 20, 30, 255}));
    enc.finish();
    EXPECT_EQ(probeVideo(dir.file("size.mp4")).frames, 1);
}

TEST(VideoEncoder, BadOptionsThrowInvalidArgument) {
    TempDir dir;
    VideoOptions o;
    o.fps = 0;
    EXPECT_THROW(VideoEncoder(dir.file("a.mp4"), 16, 16, o), std::invalid_argument);
    o = {};
    o.crf = 52;
    EXPECT_THROW(VideoEncoder(dir.file("a.mp4"), 16, 16, o), std::invalid_argument);
    EXPECT_THROW(VideoEncoder(dir.file("a.mp4"), 0, 16), std::invalid_argument);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, UnknownX264PresetThrowsNamingIt) {
    TempDir dir;
    if (!hasLibx264(dir.file("probe.mp4"))) GTEST_SKIP() << "libx264 missing";
    VideoOptions o;
    o.preset = "warpspeed";
    try {
        VideoEncoder enc(dir.file("p.mp4"), 16, 16, o);
        FAIL() << "expected std::runtime_error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("warpspeed"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, HigherCrfGivesSmallerFile) {
    TempDir dir;
    auto encode = [&](int crf) {
        const std::string file = dir.file("crf" + std::to_string(crf) + ".mp4");
        VideoOptions o;
        o.crf = crf;
        o.preset = "ultrafast";
        std::mt19937 rng(7);  // the same frames for both
        VideoEncoder enc(file, 160, 120, o);
        for (int t = 0; t < 20; ++t) enc.addFrame(noisy(160, 120, t, rng));
        enc.finish();
        return fs::file_size(file);
    };
    const auto high = encode(15), low = encode(35);
    std::printf("[ crf      ] crf 15: %ju bytes, crf 35: %ju bytes\n", std::uintmax_t(high), std::uintmax_t(low));
    // Noise at crf 15 costs several times what it costs at crf 35; ask for a 25% margin only.
    EXPECT_LT(double(low), 0.75 * double(high)) << "crf35 " << low << " bytes, crf15 " << high;
}

/// movingSquare in grey (the luma of each pixel), as the collision pictures are: yuv420p's chroma
/// subsampling then loses nothing, and crf alone decides the loss.
Image greySquare(int w, int h, int t) {
    Image img = movingSquare(w, h, t);
    for (std::size_t k = 0; k < img.pixels.size(); k += 4) {
        const auto luma = std::uint8_t((54 * img.pixels[k] + 183 * img.pixels[k + 1] + 19 * img.pixels[k + 2]) / 256);
        img.pixels[k] = img.pixels[k + 1] = img.pixels[k + 2] = luma;
    }
    return img;
}

/// Encodes `frames` grey frames (a moving square over gradients) at crf and preset, decodes
/// them back and returns the PSNR over all frames against what was encoded.
double roundTripPsnr(const TempDir& dir, int w, int h, int crf, const std::string& preset, int frames = 12) {
    const std::string file = dir.file("rt" + std::to_string(crf) + preset + ".mp4");
    VideoOptions o;
    o.crf = crf;
    o.preset = preset;
    {
        VideoEncoder enc(file, w, h, o);
        for (int t = 0; t < frames; ++t) enc.addFrame(greySquare(w, h, t));
        enc.finish();
    }
    VideoDecoder decoder(file);
    Image frame;
    PixelError error;
    int t = 0;
    while (decoder.next(frame)) {
        EXPECT_LT(t, frames) << "more frames decoded than encoded";
        error += pixelError(cropImage(frame, w, h), greySquare(w, h, t));
        ++t;
    }
    EXPECT_EQ(t, frames);
    return psnr(error.meanSquared());
}

TEST(VideoDecoder, DecodesEveryFrameInOrderAtTheCodedSize) {
    TempDir dir;
    const std::string file = dir.file("odd.mp4");
    {
        VideoEncoder enc(file, 33, 21);
        for (int t = 0; t < 7; ++t) enc.addFrame(movingSquare(33, 21, t));
        enc.finish();
    }
    VideoDecoder decoder(file);
    EXPECT_EQ(decoder.info().width, 34);
    EXPECT_EQ(decoder.info().height, 22);
    Image frame;
    int n = 0;
    while (decoder.next(frame)) {
        EXPECT_EQ(frame.width, 34);
        EXPECT_EQ(frame.height, 22);
        EXPECT_EQ(frame.at(5, 5).a, 255);
        // Each frame is nearer to its own source than to the next one's (order kept).
        const Image own = movingSquare(33, 21, n), other = movingSquare(33, 21, n + 1);
        EXPECT_LT(pixelError(cropImage(frame, 33, 21), own).sumSquared,
                  pixelError(cropImage(frame, 33, 21), other).sumSquared)
            << "frame " << n;
        ++n;
    }
    EXPECT_EQ(n, 7);
    EXPECT_FALSE(decoder.next(frame));  // stays at the end
    EXPECT_EQ(probeVideo(file).frames, 7);
}

TEST(ConcatenateMovies, JoinsPartsInOrderWithEveryFrameOnceAndNoTemporaries) {
    // A checkpointed run's movie is made of parts, each from an encoder of its own.
    TempDir dir;
    const std::vector<int> lengths{5, 1, 9};
    std::vector<std::string> parts;
    int t = 0;
    for (std::size_t p = 0; p < lengths.size(); ++p) {
        parts.push_back(dir.file("part" + std::to_string(p) + ".mp4"));
        VideoEncoder enc(parts.back(), 48, 32);
        for (int k = 0; k < lengths[p]; ++k) enc.addFrame(movingSquare(48, 32, t++));
        enc.finish();
    }
    const std::string joined = dir.file("joined.mp4");
    concatenateMovies(parts, joined);
    EXPECT_EQ(probeVideo(joined).frames, t);
    VideoDecoder decoder(joined);
    EXPECT_NEAR(decoder.info().fps, 25.0, 1e-9);
    Image frame;
    int n = 0;
    while (decoder.next(frame)) {
        const Image own = movingSquare(48, 32, n), other = movingSquare(48, 32, n + 1);
        EXPECT_LT(pixelError(frame, own).sumSquared, pixelError(frame, other).sumSquared) << "frame " << n;
        ++n;
    }
    EXPECT_EQ(n, t);
    for (const auto& entry : fs::directory_iterator(dir.path()))
        EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST(ConcatenateMovies, PartOfAnotherSizeOrMissingThrowsNamingIt) {
    TempDir dir;
    const std::string a = dir.file("a.mp4"), b = dir.file("b.mp4");
    for (const auto& [file, w] : {std::pair{a, 48}, std::pair{b, 64}}) {
        VideoEncoder enc(file, w, 32);
        enc.addFrame(movingSquare(w, 32, 0));
        enc.finish();
    }
    try {
        concatenateMovies({a, b}, dir.file("joined.mp4"));
        FAIL() << "parts of two sizes were joined";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("b.mp4"), std::string::npos) << e.what();
    }
    EXPECT_THROW(concatenateMovies({a, dir.file("missing.mp4")}, dir.file("joined.mp4")), std::runtime_error);
    EXPECT_FALSE(fs::exists(dir.file("joined.mp4")));
}

TEST(VideoDecoder, PsnrIsHighAtLowCrfAndFallsAsCrfRises) {
    TempDir dir;
    if (!hasLibx264(dir.file("probe.mp4"))) GTEST_SKIP() << "libx264 missing: crf does not apply";
    const double p0 = roundTripPsnr(dir, 96, 64, 0, "ultrafast");
    const double p18 = roundTripPsnr(dir, 96, 64, 18, "ultrafast");
    const double p35 = roundTripPsnr(dir, 96, 64, 35, "ultrafast");
    const double p51 = roundTripPsnr(dir, 96, 64, 51, "ultrafast");
    std::printf("[ psnr     ] crf 0: %.1f dB, 18: %.1f dB, 35: %.1f dB, 51: %.1f dB\n", p0, p18, p35, p51);
    // crf 0 is lossless in YUV: what is left on grey frames is the 8-bit rounding of RGB ->
    // limited-range Y -> RGB, within a level or so (measured 56.8 dB; 48 dB is an RMS error of 1).
    EXPECT_GT(p0, 48.0);
    EXPECT_GE(p0, p18);
    EXPECT_GT(p18, p35);
    EXPECT_GT(p35, p51);
    EXPECT_LT(p51, p0 - 5.0);  // the coarsest quantiser loses clearly more
}

TEST(VideoDecoder, GreyFramesRoundTripWithinOneLevelAtCrfZero) {
    // Grey has no chroma, so subsampling loses nothing: only rounding through limited range.
    TempDir dir;
    if (!hasLibx264(dir.file("probe.mp4"))) GTEST_SKIP() << "libx264 missing: crf 0 is not lossless";
    const std::string file = dir.file("grey.mp4");
    VideoOptions o;
    o.crf = 0;
    Image grey(32, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const auto v = std::uint8_t(8 * x + y % 8);
            grey.set(x, y, Rgba{v, v, v, 255});
        }
    {
        VideoEncoder enc(file, 32, 32, o);
        for (int t = 0; t < 3; ++t) enc.addFrame(grey);
        enc.finish();
    }
    VideoDecoder decoder(file);
    Image frame;
    ASSERT_TRUE(decoder.next(frame));
    EXPECT_LE(pixelError(frame, grey).maxDiff, 1);
}

TEST(VideoDecoder, MissingFileThrowsNamingIt) {
    TempDir dir;
    try {
        VideoDecoder decoder(dir.file("nothing.mp4"));
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("nothing.mp4"), std::string::npos) << e.what();
    }
}

TEST(VideoEncoder, MemoryStaysBoundedOver600Frames) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer keeps freed memory in quarantine, so VmRSS says nothing";
#endif
    TempDir dir;
    const std::string file = dir.file("long.mp4");
    // 600 frames of 320x240 are 184 MB as RGBA and 69 MB as yuv420p: an encoder that kept the
    // frames would grow far past the bound. A streaming one holds the codec's own look-ahead
    // (tens of frames at most) and the MP4 index (bytes per frame). 50 MB leaves room for the
    // allocator's and x264's working sets, which vary between builds.
    const int w = 320, h = 240, n = 600;
    std::vector<Image> pool;
    for (int t = 0; t < 8; ++t) pool.push_back(movingSquare(w, h, t));  // made before measuring
    const long before = vmRssKiB();
    ASSERT_GT(before, 0);
    long peak = before;
    {
        VideoOptions o;
        o.preset = "ultrafast";
        VideoEncoder enc(file, w, h, o);
        for (int t = 0; t < n; ++t) {
            Image img = pool[t % pool.size()];
            img.set(t % w, (t / w) % h, Rgba{255, 0, 0, 255});
            enc.addFrame(img);
            if (t % 50 == 0) peak = std::max(peak, vmRssKiB());
        }
        peak = std::max(peak, vmRssKiB());
        enc.finish();
        EXPECT_EQ(enc.framesWritten(), n);
    }
    const long growthMiB = (peak - before) / 1024;
    std::printf("[ memory   ] VmRSS %ld KiB before, peak %ld KiB while encoding %d frames\n", before, peak, n);
    EXPECT_LT(growthMiB, 50);
    EXPECT_EQ(probeVideo(file).frames, n);
}

TEST(VideoEncoder, WriteFailureThrowsNamingTheFileAndLeavesNoFile) {
    // A full disk, simulated with a file size limit: write() fails with EFBIG past 64 KiB.
    TempDir dir;
    const std::string file = dir.file("full.mp4");
    rlimit saved{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
    auto* oldHandler = signal(SIGXFSZ, SIG_IGN);
    rlimit small = saved;
    small.rlim_cur = 64 * 1024;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    std::string what;
    try {
        VideoOptions o;
        o.crf = 0;
        o.preset = "ultrafast";
        std::mt19937 rng(3);
        VideoEncoder enc(file, 320, 240, o);
        for (int t = 0; t < 200; ++t) enc.addFrame(noisy(320, 240, t, rng));
        enc.finish();
    } catch (const std::runtime_error& e) {
        what = e.what();
    }
    setrlimit(RLIMIT_FSIZE, &saved);
    signal(SIGXFSZ, oldHandler);
    ASSERT_FALSE(what.empty()) << "no error although the file could not be written";
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find("File too large"), std::string::npos) << what;
    EXPECT_TRUE(dir.entries().empty());
}

TEST(VideoEncoder, ProbeOfMissingOrBrokenFileThrowsNamingIt) {
    TempDir dir;
    const std::string missing = dir.file("missing.mp4");
    try {
        probeVideo(missing);
        FAIL();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }
    const std::string junk = dir.file("junk.mp4");
    { std::ofstream(junk) << "this is not a movie"; }
    EXPECT_THROW(probeVideo(junk), std::runtime_error);
}

TEST(VideoEncoder, FallbackToMpeg4WhenForced) {
    TempDir dir;
    const std::string file = dir.file("mpeg4.mp4");
    ::setenv("GRAINREEL_VIDEO_ENCODER", "mpeg4", 1);
    std::string codec;
    try {
        VideoEncoder enc(file, 161, 120);
        codec = enc.codecName();
        for (int t = 0; t < 12; ++t) enc.addFrame(movingSquare(161, 120, t));
        enc.finish();
    } catch (...) {
        ::unsetenv("GRAINREEL_VIDEO_ENCODER");
        throw;
    }
    ::unsetenv("GRAINREEL_VIDEO_ENCODER");
    if (codec != "mpeg4") GTEST_SKIP() << "build has no mpeg4 encoder";
    const VideoInfo info = probeVideo(file);
    EXPECT_EQ(info.codec, "mpeg4");
    EXPECT_EQ(info.frames, 12);
    EXPECT_EQ(info.width, 162);
    EXPECT_EQ(info.colorSpace, "bt709");
}

#ifdef GRAINREEL_TEST_HAS_LIBAV
namespace {

/// Y, Cb, Cr at the centre of the first decoded frame.
std::array<int, 3> firstFrameYuvAtCentre(const std::string& file) {
    AVFormatContext* fmt = nullptr;
    if (avformat_open_input(&fmt, file.c_str(), nullptr, nullptr) < 0) throw std::runtime_error("open");
    avformat_find_stream_info(fmt, nullptr);
    const AVCodec* dec = nullptr;
    const int index = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &dec, 0);
    AVCodecContext* ctx = avcodec_alloc_context3(dec);
    avcodec_parameters_to_context(ctx, fmt->streams[index]->codecpar);
    avcodec_open2(ctx, dec, nullptr);
    AVPacket* pkt = av_packet_alloc();
    AVFrame* f = av_frame_alloc();
    std::array<int, 3> yuv{-1, -1, -1};
    bool got = false;
    auto take = [&] {
        if (!got && avcodec_receive_frame(ctx, f) >= 0) {
            const int x = f->width / 2, y = f->height / 2;
            yuv = {f->data[0][y * f->linesize[0] + x], f->data[1][(y / 2) * f->linesize[1] + x / 2],
                   f->data[2][(y / 2) * f->linesize[2] + x / 2]};
            got = true;
        }
    };
    while (!got && av_read_frame(fmt, pkt) >= 0) {
        if (pkt->stream_index == index) avcodec_send_packet(ctx, pkt);
        av_packet_unref(pkt);
        take();
    }
    avcodec_send_packet(ctx, nullptr);
    take();
    av_frame_free(&f);
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
    avformat_close_input(&fmt);
    return yuv;
}

}  // namespace

TEST(VideoEncoder, SolidColoursUseBt709LimitedRange) {
    TempDir dir;
    struct Case {
        Rgba rgb;
        int y, cb, cr;  // BT.709, limited range: Y = 16 + 219 E'y, C = 128 + 224 E'c
    };
    // BT.601 would give Y 81 for red and 145 for green: the Y values tell the matrices apart.
    const Case cases[] = {{{255, 0, 0, 255}, 63, 102, 240},
                          {{0, 255, 0, 255}, 173, 42, 26},
                          {{0, 0, 255, 255}, 32, 240, 118},
                          {{255, 255, 255, 255}, 235, 128, 128},
                          {{0, 0, 0, 255}, 16, 128, 128}};
    int k = 0;
    for (const Case& c : cases) {
        const std::string file = dir.file("solid" + std::to_string(k++) + ".mp4");
        {
            VideoOptions o;
            o.crf = 5;
            VideoEncoder enc(file, 64, 64, o);
            for (int t = 0; t < 3; ++t) enc.addFrame(Image(64, 64, c.rgb));
            enc.finish();
        }
        const auto yuv = firstFrameYuvAtCentre(file);
        EXPECT_NEAR(yuv[0], c.y, 2) << int(c.rgb.r) << "," << int(c.rgb.g) << "," << int(c.rgb.b);
        EXPECT_NEAR(yuv[1], c.cb, 2) << int(c.rgb.r) << "," << int(c.rgb.g) << "," << int(c.rgb.b);
        EXPECT_NEAR(yuv[2], c.cr, 2) << int(c.rgb.r) << "," << int(c.rgb.g) << "," << int(c.rgb.b);
    }
}
#endif

TEST(VideoEncoder, PrintsEncodeTimePer1080pFrame) {
    // Timings for the speed table; never an assertion (machines and loads differ).
    using Clock = std::chrono::steady_clock;
    const int w = 1920, h = 1080, n = 30;
    std::vector<Image> frames;
    for (int t = 0; t < 4; ++t) frames.push_back(movingSquare(w, h, 40 * t));
    auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };

#ifdef GRAINREEL_TEST_HAS_LIBAV
    {
        SwsContext* sws =
            sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
        ASSERT_NE(sws, nullptr);
        const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
        sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
        AVFrame* f = av_frame_alloc();
        f->format = AV_PIX_FMT_YUV420P;
        f->width = w;
        f->height = h;
        ASSERT_GE(av_frame_get_buffer(f, 0), 0);
        const auto start = Clock::now();
        for (int t = 0; t < n; ++t) {
            const std::uint8_t* src[4] = {frames[t % frames.size()].pixels.data(), nullptr, nullptr, nullptr};
            const int stride[4] = {w * 4, 0, 0, 0};
            sws_scale(sws, src, stride, 0, h, f->data, f->linesize);
        }
        std::printf("[ timing   ] swscale RGBA->yuv420p 1920x1080: %.2f ms/frame\n", ms(Clock::now() - start) / n);
        av_frame_free(&f);
        sws_freeContext(sws);
    }
#endif
    TempDir dir;
    for (const char* preset : {"ultrafast", "veryfast"}) {
        const std::string file = dir.file(std::string(preset) + ".mp4");
        VideoOptions o;
        o.preset = preset;
        const auto start = Clock::now();
        std::string codec;
        {
            VideoEncoder enc(file, w, h, o);
            codec = enc.codecName();
            for (int t = 0; t < n; ++t) enc.addFrame(frames[t % frames.size()]);
            enc.finish();
        }
        std::printf("[ timing   ] %s %s 1920x1080 (crf %d, swscale included, %u threads): %.2f ms/frame\n",
                    codec.c_str(), preset, o.crf, std::max(1u, std::thread::hardware_concurrency()),
                    ms(Clock::now() - start) / n);
        EXPECT_EQ(probeVideo(file).frames, n);
    }
}
