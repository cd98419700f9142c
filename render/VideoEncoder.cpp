// Movies through libavcodec/libavformat/libswscale, in-process.
//
// - Encoder: libx264 (crf and preset through its private options); when the build lacks it,
//   libopenh264, then any other H.264 encoder that opens with yuv420p, then mpeg4 (all in MP4).
//   The environment variable GRAINREEL_VIDEO_ENCODER names an encoder to try before those
//   (used by the tests to exercise the fallback path; unknown names are ignored).
// - Colour: RGBA -> yuv420p through swscale with BT.709 coefficients into limited ("MPEG", tv)
//   range, and the stream tagged BT.709 primaries / transfer / matrix, limited range.
// - Odd sizes: yuv420p needs even sizes, so a W x H frame with odd W or H is padded by
//   replicating its last column and/or row; the movie is (W rounded up to even) x (H rounded
//   up to even).
// - Streaming: each frame is converted, sent to the encoder and the packets that come out are
//   muxed at once; only one RGBA padding buffer and one YUV frame are kept.
// - Files: written to ".<name>.tmp-<pid>-<n>" beside the target and renamed by finish(); the
//   destructor without a successful finish() deletes the temporary file.
// - Logging: the first encoder or decoder sets av_log_set_level(AV_LOG_ERROR) so libav and x264
//   stay quiet on the command line (render/Libav.hpp). Reading movies back: VideoDecoder.cpp.
#include "render/VideoEncoder.hpp"

#include "render/Libav.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/avutil.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace grainreel::render {

namespace {

namespace fs = std::filesystem;

using libav::fail;

std::string temporaryPathFor(const std::string& path) {
    static std::atomic<unsigned> counter{0};
    const fs::path target(path);
    std::string name(".");
    name += target.filename().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    name += '-';
    name += std::to_string(counter++);
    return (target.parent_path() / name).string();
}

bool supportsYuv420p(const AVCodec* codec) {
    if (!codec->pix_fmts) return true;  // unknown: let avcodec_open2 decide
    for (const AVPixelFormat* f = codec->pix_fmts; *f != AV_PIX_FMT_NONE; ++f)
        if (*f == AV_PIX_FMT_YUV420P) return true;
    return false;
}

/// Encoders to try, best first, each once.
std::vector<const AVCodec*> candidateEncoders() {
    std::vector<const AVCodec*> list;
    auto add = [&list](const AVCodec* c) {
        if (c && av_codec_is_encoder(c) && supportsYuv420p(c) && std::find(list.begin(), list.end(), c) == list.end())
            list.push_back(c);
    };
    if (const char* forced = std::getenv("GRAINREEL_VIDEO_ENCODER"); forced && *forced)
        add(avcodec_find_encoder_by_name(forced));
    add(avcodec_find_encoder_by_name("libx264"));
    add(avcodec_find_encoder_by_name("libopenh264"));
    void* it = nullptr;
    while (const AVCodec* c = av_codec_iterate(&it))
        if (c->type == AVMEDIA_TYPE_VIDEO && c->id == AV_CODEC_ID_H264) add(c);
    add(avcodec_find_encoder(AV_CODEC_ID_MPEG4));
    return list;
}

int evenUp(int n) { return n + (n & 1); }

}  // namespace

struct VideoEncoder::Impl {
    std::string path, tmpPath;
    int width = 0, height = 0;        ///< input size
    int encWidth = 0, encHeight = 0;  ///< even, encoded size
    VideoOptions options;

    AVFormatContext* fmt = nullptr;
    AVCodecContext* enc = nullptr;
    AVStream* stream = nullptr;
    SwsContext* sws = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    std::vector<std::uint8_t> padded;  ///< encWidth x encHeight RGBA, only for odd sizes
    std::string codec;
    long frames = 0;
    bool headerWritten = false;
    bool finished = false;
    bool failed = false;

    ~Impl() {
        release();
        if (!finished && !tmpPath.empty()) {
            std::error_code ec;
            fs::remove(tmpPath, ec);
        }
    }

    void release() noexcept {
        if (fmt && fmt->pb) avio_closep(&fmt->pb);
        if (fmt) avformat_free_context(fmt);
        fmt = nullptr;
        stream = nullptr;
        avcodec_free_context(&enc);
        sws_freeContext(sws);
        sws = nullptr;
        av_frame_free(&frame);
        av_packet_free(&packet);
    }

    void open();
    void openEncoder();
    void drain(bool flushing);
    void encode(const AVFrame* f);
    void checkUsable(const char* what) const;
};

void VideoEncoder::Impl::openEncoder() {
    const std::vector<const AVCodec*> candidates = candidateEncoders();
    if (candidates.empty())
        throw std::runtime_error("video '" + path +
                                 "': this FFmpeg build has no H.264 (libx264, "
                                 "libopenh264, h264) nor mpeg4 encoder");
    std::string tried;
    for (const AVCodec* c : candidates) {
        AVCodecContext* ctx = avcodec_alloc_context3(c);
        if (!ctx) throw std::runtime_error("video '" + path + "': out of memory");
        ctx->width = encWidth;
        ctx->height = encHeight;
        ctx->pix_fmt = AV_PIX_FMT_YUV420P;
        ctx->time_base = AVRational{1, options.fps};
        ctx->framerate = AVRational{options.fps, 1};
        ctx->sample_aspect_ratio = AVRational{1, 1};
        ctx->color_primaries = AVCOL_PRI_BT709;
        ctx->color_trc = AVCOL_TRC_BT709;
        ctx->colorspace = AVCOL_SPC_BT709;
        ctx->color_range = AVCOL_RANGE_MPEG;
        if (fmt->oformat->flags & AVFMT_GLOBALHEADER) ctx->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

        const std::string name = c->name;
        const bool x264 = name == "libx264";
        if (x264) {
            av_opt_set(ctx->priv_data, "preset", options.preset.c_str(), 0);
            av_opt_set_double(ctx->priv_data, "crf", options.crf, 0);
        } else if (c->id == AV_CODEC_ID_MPEG4) {
            // Fixed quantiser, roughly following crf: crf 20 -> q 5, crf 51 -> q 11.
            ctx->flags |= AV_CODEC_FLAG_QSCALE;
            ctx->global_quality = FF_QP2LAMBDA * std::clamp(options.crf / 5 + 1, 1, 31);
            ctx->gop_size = std::max(12, options.fps * 2);  // a key frame every two seconds
        } else {
            // Other H.264 encoders: no crf; a generous bit rate for the size.
            ctx->bit_rate = std::int64_t(encWidth) * encHeight * options.fps / 4;
            ctx->gop_size = std::max(12, options.fps * 2);
        }

        const int err = avcodec_open2(ctx, c, nullptr);
        if (err >= 0) {
            enc = ctx;
            codec = name;
            return;
        }
        avcodec_free_context(&ctx);
        if (x264)  // libx264 is there but refuses the options: say so instead of falling back
            fail(path,
                 "cannot open libx264 with preset '" + options.preset + "' and crf " + std::to_string(options.crf),
                 err);
        tried += (tried.empty() ? "" : ", ") + name + " (" + libav::errorText(err) + ")";
    }
    throw std::runtime_error("video '" + path + "': no encoder could be opened; tried " + tried);
}

void VideoEncoder::Impl::open() {
    libav::quietOnce();
    if (width <= 0 || height <= 0)
        throw std::invalid_argument("video '" + path + "': bad frame size " + std::to_string(width) + "x" +
                                    std::to_string(height));
    if (options.fps <= 0) throw std::invalid_argument("video '" + path + "': fps must be positive");
    if (options.crf < 0 || options.crf > 51) throw std::invalid_argument("video '" + path + "': crf must lie in 0..51");
    encWidth = evenUp(width);
    encHeight = evenUp(height);
    tmpPath = temporaryPathFor(path);

    int err = avformat_alloc_output_context2(&fmt, nullptr, "mp4", tmpPath.c_str());
    if (err < 0 || !fmt) fail(path, "cannot set up the MP4 muxer", err < 0 ? err : AVERROR(ENOMEM));

    openEncoder();

    stream = avformat_new_stream(fmt, nullptr);
    if (!stream) fail(path, "cannot add a stream", AVERROR(ENOMEM));
    stream->time_base = enc->time_base;
    stream->avg_frame_rate = enc->framerate;
    stream->r_frame_rate = enc->framerate;
    err = avcodec_parameters_from_context(stream->codecpar, enc);
    if (err < 0) fail(path, "cannot copy the codec parameters", err);

    err = avio_open(&fmt->pb, tmpPath.c_str(), AVIO_FLAG_WRITE);
    if (err < 0) fail(path, "cannot create the temporary file '" + tmpPath + "'", err);

    AVDictionary* muxOptions = nullptr;
    av_dict_set(&muxOptions, "movflags", "+faststart", 0);
    err = avformat_write_header(fmt, &muxOptions);
    av_dict_free(&muxOptions);
    if (err < 0) fail(path, "cannot write the MP4 header", err);
    headerWritten = true;

    frame = av_frame_alloc();
    packet = av_packet_alloc();
    if (!frame || !packet) fail(path, "cannot allocate a frame", AVERROR(ENOMEM));
    frame->format = AV_PIX_FMT_YUV420P;
    frame->width = encWidth;
    frame->height = encHeight;
    frame->color_primaries = AVCOL_PRI_BT709;
    frame->color_trc = AVCOL_TRC_BT709;
    frame->colorspace = AVCOL_SPC_BT709;
    frame->color_range = AVCOL_RANGE_MPEG;
    err = av_frame_get_buffer(frame, 0);
    if (err < 0) fail(path, "cannot allocate a frame", err);

    sws = sws_getContext(encWidth, encHeight, AV_PIX_FMT_RGBA, encWidth, encHeight, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                         nullptr, nullptr, nullptr);
    if (!sws) fail(path, "cannot set up the RGBA -> yuv420p conversion", AVERROR(EINVAL));
    // Source: full-range RGB; destination: BT.709 matrix, limited range.
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    if (sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16) < 0)
        fail(path, "swscale refuses BT.709 limited-range output", AVERROR(ENOSYS));

    if (width != encWidth || height != encHeight) padded.resize(std::size_t(encWidth) * encHeight * 4);
}

void VideoEncoder::Impl::checkUsable(const char* what) const {
    if (finished) throw std::logic_error("video '" + path + "': " + what + " after finish()");
    if (failed) throw std::runtime_error("video '" + path + "': " + what + " after an earlier error");
}

void VideoEncoder::Impl::drain(bool flushing) {
    for (;;) {
        int err = avcodec_receive_packet(enc, packet);
        if (err == AVERROR(EAGAIN) && !flushing) return;
        if (err == AVERROR_EOF) return;
        if (err < 0) fail(path, "encoding failed", err);
        av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
        packet->stream_index = stream->index;
        err = av_interleaved_write_frame(fmt, packet);  // takes the packet's reference
        if (err >= 0 && fmt->pb->error < 0) err = fmt->pb->error;
        if (err < 0) fail(path, "cannot write to '" + tmpPath + "'", err);
    }
}

void VideoEncoder::Impl::encode(const AVFrame* f) {
    int err = avcodec_send_frame(enc, f);
    if (err < 0) fail(path, "encoding failed", err);
    drain(f == nullptr);
}

VideoEncoder::VideoEncoder(const std::string& path, int width, int height, const VideoOptions& options)
    : m_impl(std::make_unique<Impl>()) {
    m_impl->path = path;
    m_impl->width = width;
    m_impl->height = height;
    m_impl->options = options;
    m_impl->open();  // on a throw, ~Impl frees what was opened and deletes the temporary file
}

VideoEncoder::~VideoEncoder() = default;

void VideoEncoder::addFrame(const Image& image) {
    Impl& d = *m_impl;
    d.checkUsable("addFrame");
    if (image.width != d.width || image.height != d.height ||
        image.pixels.size() != std::size_t(d.width) * d.height * 4)
        throw std::invalid_argument("video '" + d.path + "': frame is " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + ", expected " + std::to_string(d.width) + "x" +
                                    std::to_string(d.height));
    try {
        const std::uint8_t* rgba = image.pixels.data();
        if (!d.padded.empty()) {
            // Replicate the last column and row into the even-sized buffer.
            const std::size_t inRow = std::size_t(d.width) * 4, outRow = std::size_t(d.encWidth) * 4;
            for (int y = 0; y < d.encHeight; ++y) {
                const std::uint8_t* src = rgba + std::size_t(std::min(y, d.height - 1)) * inRow;
                std::uint8_t* dst = d.padded.data() + std::size_t(y) * outRow;
                std::memcpy(dst, src, inRow);
                if (d.encWidth != d.width) std::memcpy(dst + inRow, src + inRow - 4, 4);
            }
            rgba = d.padded.data();
        }
        int err = av_frame_make_writable(d.frame);
        if (err < 0) fail(d.path, "cannot get a writable frame", err);
        const std::uint8_t* srcData[4] = {rgba, nullptr, nullptr, nullptr};
        const int srcStride[4] = {d.encWidth * 4, 0, 0, 0};
        sws_scale(d.sws, srcData, srcStride, 0, d.encHeight, d.frame->data, d.frame->linesize);
        d.frame->pts = d.frames;
        if (d.enc->flags & AV_CODEC_FLAG_QSCALE) d.frame->quality = d.enc->global_quality;
        d.encode(d.frame);
        ++d.frames;
    } catch (...) {
        d.failed = true;
        throw;
    }
}

void VideoEncoder::finish() {
    Impl& d = *m_impl;
    if (d.finished) return;
    d.checkUsable("finish");
    try {
        d.encode(nullptr);
        int err = av_write_trailer(d.fmt);
        if (err >= 0 && d.fmt->pb->error < 0) err = d.fmt->pb->error;
        if (err < 0) fail(d.path, "cannot finish '" + d.tmpPath + "'", err);
        err = avio_closep(&d.fmt->pb);
        if (err < 0) fail(d.path, "cannot close '" + d.tmpPath + "'", err);
        d.release();
        std::error_code ec;
        fs::rename(d.tmpPath, d.path, ec);
        if (ec)
            throw std::runtime_error("video '" + d.path + "': cannot rename '" + d.tmpPath +
                                     "' into place: " + ec.message());
        d.finished = true;
    } catch (...) {
        d.failed = true;
        throw;
    }
}

std::string VideoEncoder::codecName() const { return m_impl->codec; }

long VideoEncoder::framesWritten() const { return m_impl->frames; }

void concatenateMovies(const std::vector<std::string>& parts, const std::string& path) {
    libav::quietOnce();
    if (parts.empty()) throw std::invalid_argument("video '" + path + "': no parts to join");
    const std::string tmpPath = temporaryPathFor(path);
    AVFormatContext* out = nullptr;
    AVFormatContext* in = nullptr;
    AVPacket* packet = av_packet_alloc();
    bool done = false;
    struct Cleanup {
        AVFormatContext*& out;
        AVFormatContext*& in;
        AVPacket*& packet;
        const std::string& tmpPath;
        bool& done;
        ~Cleanup() {
            if (in) avformat_close_input(&in);
            if (out && out->pb) avio_closep(&out->pb);
            if (out) avformat_free_context(out);
            av_packet_free(&packet);
            if (!done) {
                std::error_code ec;
                fs::remove(tmpPath, ec);
            }
        }
    } cleanup{out, in, packet, tmpPath, done};
    if (!packet) fail(path, "cannot allocate a packet", AVERROR(ENOMEM));

    int err = avformat_alloc_output_context2(&out, nullptr, "mp4", tmpPath.c_str());
    if (err < 0 || !out) fail(path, "cannot set up the MP4 muxer", err < 0 ? err : AVERROR(ENOMEM));
    // Each part's reorder delay (its first packet's pts - dts) may differ: a part of one frame
    // has none. The joined stream gets the largest, and decode times one frame apart from there,
    // which keeps every dts <= its pts and the dts rising across the joins.
    const auto openPart = [&](const std::string& part) -> const AVStream* {
        err = avformat_open_input(&in, part.c_str(), nullptr, nullptr);
        if (err < 0) fail(part, "cannot open this part of " + path, err);
        err = avformat_find_stream_info(in, nullptr);
        if (err < 0) fail(part, "cannot read this part of " + path, err);
        const int index = av_find_best_stream(in, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
        if (index < 0) fail(part, "no video stream in this part of " + path, index);
        return in->streams[index];
    };
    std::vector<double> delays;  // per part, in seconds
    for (const std::string& part : parts) {
        const AVStream* inStream = openPart(part);
        double delay = 0.0;
        while ((err = av_read_frame(in, packet)) >= 0) {
            const bool video = packet->stream_index == inStream->index;
            if (video && packet->pts != AV_NOPTS_VALUE && packet->dts != AV_NOPTS_VALUE)
                delay = std::max(0.0, double(packet->pts - packet->dts) * av_q2d(inStream->time_base));
            av_packet_unref(packet);
            if (video) break;
        }
        delays.push_back(delay);
        avformat_close_input(&in);
    }
    const double largestDelay = *std::max_element(delays.begin(), delays.end());

    AVStream* outStream = nullptr;
    std::int64_t offset = 0;   // where the next part starts, in outStream's time base
    std::int64_t decoded = 0;  // packets written so far
    std::int64_t frameDuration = 0, delay = 0;
    for (const std::string& part : parts) {
        const AVStream* inStream = openPart(part);
        if (!outStream) {
            outStream = avformat_new_stream(out, nullptr);
            if (!outStream) fail(path, "cannot add a stream", AVERROR(ENOMEM));
            err = avcodec_parameters_copy(outStream->codecpar, inStream->codecpar);
            if (err < 0) fail(path, "cannot copy the codec parameters", err);
            outStream->codecpar->codec_tag = 0;
            outStream->time_base = inStream->time_base;
            outStream->avg_frame_rate = inStream->avg_frame_rate;
            outStream->r_frame_rate = inStream->r_frame_rate;
            err = avio_open(&out->pb, tmpPath.c_str(), AVIO_FLAG_WRITE);
            if (err < 0) fail(path, "cannot create the temporary file '" + tmpPath + "'", err);
            AVDictionary* muxOptions = nullptr;
            av_dict_set(&muxOptions, "movflags", "+faststart", 0);
            err = avformat_write_header(out, &muxOptions);  // may change outStream->time_base
            av_dict_free(&muxOptions);
            if (err < 0) fail(path, "cannot write the MP4 header", err);
            const AVRational rate = inStream->avg_frame_rate.num > 0 ? inStream->avg_frame_rate : AVRational{25, 1};
            frameDuration = std::max<std::int64_t>(1, av_rescale_q(1, av_inv_q(rate), outStream->time_base));
            delay = frameDuration * std::llround(largestDelay * av_q2d(rate));
        } else if (inStream->codecpar->codec_id != outStream->codecpar->codec_id ||
                   inStream->codecpar->width != outStream->codecpar->width ||
                   inStream->codecpar->height != outStream->codecpar->height) {
            throw std::runtime_error("video '" + part + "': its codec or size differs from the first part of " + path);
        }
        std::int64_t first = AV_NOPTS_VALUE, end = offset;
        while ((err = av_read_frame(in, packet)) >= 0) {
            if (packet->stream_index != inStream->index || packet->pts == AV_NOPTS_VALUE) {
                av_packet_unref(packet);
                continue;
            }
            av_packet_rescale_ts(packet, inStream->time_base, outStream->time_base);
            if (first == AV_NOPTS_VALUE) first = packet->pts;  // the key frame: the part's earliest
            packet->pts = packet->pts - first + offset;
            packet->dts = decoded++ * frameDuration - delay;
            if (packet->duration <= 0) packet->duration = frameDuration;
            end = std::max(end, packet->pts + packet->duration);
            packet->stream_index = outStream->index;
            packet->pos = -1;
            err = av_interleaved_write_frame(out, packet);
            if (err < 0) fail(path, "cannot write a packet of '" + part + "'", err);
        }
        if (err != AVERROR_EOF) fail(part, "cannot read this part of " + path, err);
        offset = end;
        avformat_close_input(&in);
    }
    err = av_write_trailer(out);
    if (err < 0) fail(path, "cannot write the MP4 trailer", err);
    avio_closep(&out->pb);
    std::error_code ec;
    fs::rename(tmpPath, path, ec);
    if (ec)
        throw std::runtime_error("video '" + path + "': cannot rename the finished movie into place: " + ec.message());
    done = true;
}

}  // namespace grainreel::render
