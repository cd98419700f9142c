// Reading movies back: libavformat demuxes, libavcodec decodes, libswscale converts to RGBA.
//
// - The decode loop follows libavcodec's send/receive API: frames are received until the decoder
//   wants input (EAGAIN), then the next packet of the video stream is sent; at the end of the
//   file a null packet flushes the frames the decoder still holds (B-frames' reordering).
// - Colour: the frame's matrix and range decide the conversion (unspecified: BT.709 limited,
//   what VideoEncoder tags). SWS_ACCURATE_RND and SWS_FULL_CHR_H_INT keep the rounding and the
//   chroma interpolation as exact as swscale goes, so a lossless stream measures the colour
//   round trip alone.
#include "render/VideoDecoder.hpp"

#include "render/Libav.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

namespace grainreel::render {

using libav::fail;

struct VideoDecoder::Impl {
    std::string path;
    AVFormatContext* fmt = nullptr;
    AVCodecContext* dec = nullptr;
    AVPacket* packet = nullptr;
    AVFrame* frame = nullptr;
    SwsContext* sws = nullptr;
    int stream = -1;
    bool flushed = false;  ///< the null packet was sent: only buffered frames remain
    bool ended = false;
    VideoInfo info;

    ~Impl() {
        sws_freeContext(sws);
        av_frame_free(&frame);
        av_packet_free(&packet);
        avcodec_free_context(&dec);
        avformat_close_input(&fmt);
    }

    void open();
    bool decodeOne();  ///< the next frame in `frame`; false at the end
    void convert(Image& out);
};

void VideoDecoder::Impl::open() {
    libav::quietOnce();
    int err = avformat_open_input(&fmt, path.c_str(), nullptr, nullptr);
    if (err < 0) fail(path, "cannot open", err);
    err = avformat_find_stream_info(fmt, nullptr);
    if (err < 0) fail(path, "cannot read the stream info", err);
    const AVCodec* decoder = nullptr;
    stream = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
    if (stream < 0) fail(path, "no video stream", stream);
    const AVStream* st = fmt->streams[stream];

    info.codec = avcodec_get_name(st->codecpar->codec_id);
    info.width = st->codecpar->width;
    info.height = st->codecpar->height;
    const AVRational rate =
        st->avg_frame_rate.num > 0 && st->avg_frame_rate.den > 0 ? st->avg_frame_rate : st->r_frame_rate;
    info.fps = rate.den > 0 ? av_q2d(rate) : 0.0;
    if (const char* s = av_get_pix_fmt_name(AVPixelFormat(st->codecpar->format))) info.pixelFormat = s;
    if (const char* s = av_color_space_name(st->codecpar->color_space)) info.colorSpace = s;
    if (const char* s = av_color_primaries_name(st->codecpar->color_primaries)) info.colorPrimaries = s;
    if (const char* s = av_color_transfer_name(st->codecpar->color_trc)) info.colorTransfer = s;
    if (const char* s = av_color_range_name(st->codecpar->color_range)) info.colorRange = s;

    if (!decoder) fail(path, "no decoder for " + info.codec, AVERROR_DECODER_NOT_FOUND);
    dec = avcodec_alloc_context3(decoder);
    packet = av_packet_alloc();
    frame = av_frame_alloc();
    if (!dec || !packet || !frame) fail(path, "cannot allocate a decoder", AVERROR(ENOMEM));
    err = avcodec_parameters_to_context(dec, st->codecpar);
    if (err < 0) fail(path, "cannot set up the decoder", err);
    err = avcodec_open2(dec, decoder, nullptr);
    if (err < 0) fail(path, "cannot open the " + info.codec + " decoder", err);
}

bool VideoDecoder::Impl::decodeOne() {
    if (ended) return false;
    av_frame_unref(frame);
    for (;;) {
        const int r = avcodec_receive_frame(dec, frame);
        if (r == 0) return true;
        if (r == AVERROR_EOF) {
            ended = true;
            return false;
        }
        if (r != AVERROR(EAGAIN)) fail(path, "decoding failed", r);
        // The decoder wants input: the next packet of our stream, or the flush at the end.
        for (;;) {
            int err = av_read_frame(fmt, packet);
            if (err == AVERROR_EOF) {
                if (flushed) {
                    ended = true;
                    return false;
                }
                err = avcodec_send_packet(dec, nullptr);
                if (err < 0 && err != AVERROR_EOF) fail(path, "decoding failed", err);
                flushed = true;
                break;
            }
            if (err < 0) fail(path, "cannot read", err);
            const bool ours = packet->stream_index == stream;
            if (ours) err = avcodec_send_packet(dec, packet);
            av_packet_unref(packet);
            if (err < 0) fail(path, "decoding failed", err);
            if (ours) break;
        }
    }
}

void VideoDecoder::Impl::convert(Image& out) {
    const int w = frame->width, h = frame->height;
    sws = sws_getCachedContext(sws, w, h, AVPixelFormat(frame->format), w, h, AV_PIX_FMT_RGBA,
                               SWS_BILINEAR | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr, nullptr, nullptr);
    if (!sws) fail(path, "cannot set up the conversion to RGBA", AVERROR(EINVAL));
    const int matrix = frame->colorspace == AVCOL_SPC_BT470BG || frame->colorspace == AVCOL_SPC_SMPTE170M
                           ? SWS_CS_ITU601
                           : SWS_CS_ITU709;
    const int fullRange = frame->color_range == AVCOL_RANGE_JPEG ? 1 : 0;
    const int* table = sws_getCoefficients(matrix);
    if (sws_setColorspaceDetails(sws, table, fullRange, table, 1, 0, 1 << 16, 1 << 16) < 0)
        fail(path, "swscale refuses the colour conversion", AVERROR(ENOSYS));
    out.width = w;
    out.height = h;
    out.pixels.assign(std::size_t(w) * h * 4, 255);
    std::uint8_t* dst[4] = {out.pixels.data(), nullptr, nullptr, nullptr};
    const int dstStride[4] = {w * 4, 0, 0, 0};
    sws_scale(sws, frame->data, frame->linesize, 0, h, dst, dstStride);
}

VideoDecoder::VideoDecoder(const std::string& path) : m_impl(std::make_unique<Impl>()) {
    m_impl->path = path;
    m_impl->open();
}

VideoDecoder::~VideoDecoder() = default;

const VideoInfo& VideoDecoder::info() const { return m_impl->info; }

bool VideoDecoder::next(Image& out) {
    if (!m_impl->decodeOne()) return false;
    m_impl->convert(out);
    return true;
}

bool VideoDecoder::skip() { return m_impl->decodeOne(); }

VideoInfo probeVideo(const std::string& path) {
    VideoDecoder decoder(path);
    VideoInfo info = decoder.info();
    while (decoder.skip()) ++info.frames;
    return info;
}

}  // namespace grainreel::render
