#include "movie.h"

#include <algorithm>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace gs::render {

namespace {

std::string averr(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, buf, sizeof buf);
    return buf;
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int code) {
    throw std::runtime_error("movie " + path + ": " + what + ": " + averr(code));
}

} // namespace

struct MovieWriter::Impl {
    std::string path;
    int w = 0, h = 0;
    MovieSettings s;
    AVFormatContext* oc = nullptr;
    AVCodecContext* cc = nullptr;
    AVStream* st = nullptr;
    AVFrame* frame = nullptr; // pooled: one YUV frame reused for every add
    AVPacket* pkt = nullptr;
    SwsContext* sws = nullptr;
    long long n = 0;
    bool header = false, finished = false;

    ~Impl() {
        sws_freeContext(sws);
        av_packet_free(&pkt);
        av_frame_free(&frame);
        avcodec_free_context(&cc);
        if (oc) {
            if (oc->pb) avio_closep(&oc->pb);
            avformat_free_context(oc);
        }
    }

    void drain(bool flush) {
        for (;;) {
            int r = avcodec_receive_packet(cc, pkt);
            if (r == AVERROR(EAGAIN) || (flush && r == AVERROR_EOF)) return;
            if (r == AVERROR_EOF) return;
            if (r < 0) fail(path, "encoding", r);
            av_packet_rescale_ts(pkt, cc->time_base, st->time_base);
            pkt->stream_index = st->index;
            r = av_interleaved_write_frame(oc, pkt); // takes the packet's reference
            if (r < 0) fail(path, "writing a packet", r);
        }
    }
};

const std::vector<std::string>& x264Presets() {
    static const std::vector<std::string> presets = {"ultrafast", "superfast", "veryfast", "faster", "fast",
                                                     "medium",    "slow",      "slower",   "veryslow"};
    return presets;
}

MovieWriter::MovieWriter(const std::string& path, int width, int height, MovieSettings s)
    : impl_(std::make_unique<Impl>()) {
    Impl& I = *impl_;
    I.path = path;
    I.w = width;
    I.h = height;
    I.s = s;
    // x264's and the muxer's per-file summaries are noise for a CLI; errors still print.
    if (av_log_get_level() == AV_LOG_INFO) av_log_set_level(AV_LOG_ERROR);
    if (width <= 0 || height <= 0 || width % 2 || height % 2)
        throw std::invalid_argument("movie " + path + ": size " + std::to_string(width) + "x" +
                                    std::to_string(height) + " must be positive and even (yuv420p)");
    if (s.fps <= 0 || s.fps > 1000) throw std::invalid_argument("movie " + path + ": fps " + std::to_string(s.fps) + " outside 1..1000");
    if (s.crf < 0 || s.crf > 51) throw std::invalid_argument("movie " + path + ": crf " + std::to_string(s.crf) + " outside 0..51");
    if (std::find(x264Presets().begin(), x264Presets().end(), s.preset) == x264Presets().end()) {
        std::string list;
        for (const std::string& p : x264Presets()) list += (list.empty() ? "" : ", ") + p;
        throw std::invalid_argument("movie " + path + ": preset '" + s.preset + "' is not an x264 preset: " + list);
    }
    if (s.threads < 0) throw std::invalid_argument("movie " + path + ": threads must be >= 0");

    int r = avformat_alloc_output_context2(&I.oc, nullptr, "mp4", path.c_str());
    if (r < 0 || !I.oc) fail(path, "creating the MP4 muxer", r);
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) throw std::runtime_error("movie " + path + ": FFmpeg has no libx264 encoder");
    I.st = avformat_new_stream(I.oc, nullptr);
    I.cc = avcodec_alloc_context3(codec);
    if (!I.st || !I.cc) throw std::runtime_error("movie " + path + ": out of memory");
    AVCodecContext* cc = I.cc;
    cc->width = width;
    cc->height = height;
    cc->pix_fmt = AV_PIX_FMT_YUV420P;
    cc->time_base = AVRational{1, s.fps};
    cc->framerate = AVRational{s.fps, 1};
    cc->gop_size = 2 * s.fps;
    cc->thread_count = s.threads;
    cc->color_primaries = AVCOL_PRI_BT709;
    cc->color_trc = AVCOL_TRC_BT709;
    cc->colorspace = AVCOL_SPC_BT709;
    cc->color_range = AVCOL_RANGE_MPEG;
    if (I.oc->oformat->flags & AVFMT_GLOBALHEADER) cc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary* opts = nullptr;
    av_dict_set(&opts, "preset", s.preset.c_str(), 0);
    av_dict_set(&opts, "crf", std::to_string(s.crf).c_str(), 0);
    r = avcodec_open2(cc, codec, &opts);
    av_dict_free(&opts);
    if (r < 0) fail(path, "opening libx264 (preset '" + s.preset + "')", r);
    r = avcodec_parameters_from_context(I.st->codecpar, cc);
    if (r < 0) fail(path, "stream parameters", r);
    I.st->time_base = cc->time_base;
    I.st->avg_frame_rate = cc->framerate;

    r = avio_open(&I.oc->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (r < 0) fail(path, "opening the file", r);
    AVDictionary* fopts = nullptr;
    av_dict_set(&fopts, "movflags", s.fragmented ? "+frag_every_frame+empty_moov+default_base_moof" : "+faststart", 0);
    r = avformat_write_header(I.oc, &fopts);
    av_dict_free(&fopts);
    if (r < 0) fail(path, "writing the header", r);
    I.header = true;

    I.frame = av_frame_alloc();
    I.pkt = av_packet_alloc();
    if (!I.frame || !I.pkt) throw std::runtime_error("movie " + path + ": out of memory");
    I.frame->format = cc->pix_fmt;
    I.frame->width = width;
    I.frame->height = height;
    I.frame->color_primaries = cc->color_primaries;
    I.frame->color_trc = cc->color_trc;
    I.frame->colorspace = cc->colorspace;
    I.frame->color_range = cc->color_range;
    r = av_frame_get_buffer(I.frame, 0);
    if (r < 0) fail(path, "allocating a frame", r);

    I.sws = sws_getContext(width, height, AV_PIX_FMT_RGBA, width, height, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                           nullptr, nullptr, nullptr);
    if (!I.sws) throw std::runtime_error("movie " + path + ": swscale cannot convert RGBA to yuv420p");
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    // source RGB full range; destination BT.709 limited range
    sws_setColorspaceDetails(I.sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
}

MovieWriter::~MovieWriter() {
    if (impl_ && impl_->header && !impl_->finished) {
        try {
            finish();
        } catch (const std::exception& e) {
            std::fprintf(stderr, "grainscope: %s\n", e.what());
        }
    }
}

void MovieWriter::add(const Image& img) {
    Impl& I = *impl_;
    if (I.finished) throw std::logic_error("movie " + I.path + ": add after finish");
    if (img.w != I.w || img.h != I.h)
        throw std::invalid_argument("movie " + I.path + ": frame " + std::to_string(img.w) + "x" +
                                    std::to_string(img.h) + " differs from the movie's " + std::to_string(I.w) +
                                    "x" + std::to_string(I.h));
    int r = av_frame_make_writable(I.frame);
    if (r < 0) fail(I.path, "frame buffer", r);
    const std::uint8_t* src[1] = {img.rgba.data()};
    const int stride[1] = {4 * img.w};
    sws_scale(I.sws, src, stride, 0, img.h, I.frame->data, I.frame->linesize);
    I.frame->pts = I.n++;
    r = avcodec_send_frame(I.cc, I.frame);
    if (r < 0) fail(I.path, "sending a frame to the encoder", r);
    I.drain(false);
}

void MovieWriter::finish() {
    Impl& I = *impl_;
    if (I.finished) return;
    I.finished = true;
    int r = avcodec_send_frame(I.cc, nullptr);
    if (r < 0) fail(I.path, "flushing the encoder", r);
    I.drain(true);
    r = av_write_trailer(I.oc);
    if (r < 0) fail(I.path, "writing the trailer", r);
    r = avio_closep(&I.oc->pb);
    if (r < 0) fail(I.path, "closing the file", r);
}

const std::string& MovieWriter::path() const { return impl_->path; }
long long MovieWriter::frames() const { return impl_->n; }

namespace {

// The whole top-level boxes of an MP4 in order (type, end offset), up to the first one the file
// cuts short; `length` gets the file's.
struct Box {
    std::string type;
    std::uint64_t end = 0;
};
std::vector<Box> topBoxes(std::ifstream& in, std::uint64_t& length) {
    in.seekg(0, std::ios::end);
    length = static_cast<std::uint64_t>(in.tellg());
    std::vector<Box> boxes;
    unsigned char hdr[16];
    std::uint64_t pos = 0;
    while (pos + 8 <= length) {
        in.seekg(static_cast<std::streamoff>(pos));
        if (!in.read(reinterpret_cast<char*>(hdr), 8)) break;
        std::uint64_t size = (std::uint64_t(hdr[0]) << 24) | (hdr[1] << 16) | (hdr[2] << 8) | hdr[3];
        if (size == 1) { // a 64-bit size follows
            if (!in.read(reinterpret_cast<char*>(hdr + 8), 8)) break;
            size = 0;
            for (int k = 8; k < 16; ++k) size = (size << 8) | hdr[k];
        }
        if (size < 8 || pos + size > length) break; // cut off in the middle of this box
        pos += size;
        boxes.push_back({std::string(reinterpret_cast<char*>(hdr + 4), 4), pos});
    }
    in.clear();
    return boxes;
}

// Is moov ahead of mdat?
bool moovFirst(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::uint64_t length = 0;
    for (const Box& b : topBoxes(in, length)) {
        if (b.type == "moov") return true;
        if (b.type == "mdat") return false;
    }
    return false;
}

} // namespace

long long repairFragmentedMovie(const std::string& path, long long* fragments) {
    if (fragments) *fragments = 0;
    std::ifstream in(path, std::ios::binary);
    if (!in) return -1;
    std::uint64_t length = 0, keep = 0; // keep: the end of the last whole moof + mdat (or of the moov)
    bool fragmented = false, pending_moof = false, moov = false;
    for (const Box& b : topBoxes(in, length)) {
        if (b.type == "moov" || b.type == "ftyp" || b.type == "mfra") keep = b.end; // mfra: a finished file's index
        moov = moov || b.type == "moov";
        if (b.type == "moof") fragmented = pending_moof = true;
        if (b.type == "mdat" && pending_moof) {
            pending_moof = false, keep = b.end;
            if (fragments) ++*fragments;
        }
    }
    if (!moov && !fragmented) // killed before its header was whole (or a plain film before its moov): no frame plays
        return fragments ? 0 : -1;
    if (!fragmented && keep < length) return -1; // not ours to mend: a plain MP4 without its moov
    if (!fragmented && fragments) { // a whole header and nothing after it: killed before its first frame, if
        in.seekg(0);                // the header is a fragmented one (its mvex), else a plain film
        std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(length, 4096)), '\0');
        in.read(head.data(), static_cast<std::streamsize>(head.size()));
        if (head.find("mvex") == std::string::npos) return -1;
    }
    if (keep == length) return 0;
    in.close();
    std::error_code ec;
    std::filesystem::resize_file(path, keep, ec);
    return ec ? -1 : static_cast<long long>(length - keep);
}

MovieProbe probeMovie(const std::string& path) {
    AVFormatContext* ic = nullptr;
    int r = avformat_open_input(&ic, path.c_str(), nullptr, nullptr);
    if (r < 0) fail(path, "opening", r);
    struct Guard {
        AVFormatContext*& ic;
        AVCodecContext* dc = nullptr;
        AVPacket* pkt = nullptr;
        AVFrame* frame = nullptr;
        ~Guard() {
            av_frame_free(&frame);
            av_packet_free(&pkt);
            avcodec_free_context(&dc);
            avformat_close_input(&ic);
        }
    } g{ic};
    r = avformat_find_stream_info(ic, nullptr);
    if (r < 0) fail(path, "reading stream info", r);
    const AVCodec* dec = nullptr;
    const int idx = av_find_best_stream(ic, AVMEDIA_TYPE_VIDEO, -1, -1, &dec, 0);
    if (idx < 0 || !dec) fail(path, "finding a video stream", idx < 0 ? idx : AVERROR_DECODER_NOT_FOUND);
    AVStream* st = ic->streams[idx];
    g.dc = avcodec_alloc_context3(dec);
    g.pkt = av_packet_alloc();
    g.frame = av_frame_alloc();
    if (!g.dc || !g.pkt || !g.frame) throw std::runtime_error("probe " + path + ": out of memory");
    avcodec_parameters_to_context(g.dc, st->codecpar);
    g.dc->thread_count = 1;
    r = avcodec_open2(g.dc, dec, nullptr);
    if (r < 0) fail(path, "opening the decoder", r);

    MovieProbe p;
    p.w = st->codecpar->width;
    p.h = st->codecpar->height;
    p.fps = st->avg_frame_rate.den ? av_q2d(st->avg_frame_rate) : av_q2d(st->r_frame_rate);
    p.codec = avcodec_get_name(st->codecpar->codec_id);
    const char* pf = av_get_pix_fmt_name(static_cast<AVPixelFormat>(st->codecpar->format));
    p.pix_fmt = pf ? pf : "";
    p.bt709 = st->codecpar->color_primaries == AVCOL_PRI_BT709 && st->codecpar->color_trc == AVCOL_TRC_BT709 &&
              st->codecpar->color_space == AVCOL_SPC_BT709;
    auto receive = [&] {
        for (;;) {
            const int rr = avcodec_receive_frame(g.dc, g.frame);
            if (rr == AVERROR(EAGAIN) || rr == AVERROR_EOF) return;
            if (rr < 0) fail(path, "decoding", rr);
            ++p.frames;
            av_frame_unref(g.frame);
        }
    };
    while ((r = av_read_frame(ic, g.pkt)) >= 0) {
        if (g.pkt->stream_index == idx) {
            const int rs = avcodec_send_packet(g.dc, g.pkt);
            av_packet_unref(g.pkt);
            if (rs < 0) fail(path, "decoding", rs);
            receive();
        } else {
            av_packet_unref(g.pkt);
        }
    }
    if (r != AVERROR_EOF) fail(path, "reading packets", r);
    avcodec_send_packet(g.dc, nullptr);
    receive();
    p.moov_first = moovFirst(path);
    return p;
}

} // namespace gs::render
