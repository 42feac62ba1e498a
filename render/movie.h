// MP4 movies of Images: H.264 (libx264), yuv420p, BT.709 (tagged, and the RGB -> YUV matrix
// set to it; swscale's default is BT.601), limited range, +faststart (moov ahead of mdat),
// global header. Width and height must be even (yuv420p).
#pragma once

#include "image.h"

#include <memory>
#include <string>
#include <vector>

namespace gs::render {

struct MovieSettings {
    int fps = 30;
    int crf = 23;                     // x264 constant rate factor (0..51, lower = better)
    std::string preset = "veryfast";  // x264 preset
    int threads = 1;                  // x264 threads (0 = x264 decides: all cores)
    // Fragmented MP4 (an empty moov first, then a fragment a frame): a film cut short by a
    // kill still plays up to the last frame the encoder had given out. For films made beside a run;
    // the others are +faststart (one moov, moved to the front at finish()).
    bool fragmented = false;
};

// x264's presets, fastest first: what MovieSettings::preset may be.
const std::vector<std::string>& x264Presets();

class MovieWriter {
public:
    // Opens `path` (created or truncated) and writes the header. Throws std::runtime_error
    // naming the path and FFmpeg's cause; std::invalid_argument for odd sizes or bad settings.
    MovieWriter(const std::string& path, int width, int height, MovieSettings s = {});
    // Finishes the file if finish() was not called (errors then go to stderr).
    ~MovieWriter();
    MovieWriter(const MovieWriter&) = delete;
    MovieWriter& operator=(const MovieWriter&) = delete;

    // Appends one frame; its size must be the movie's.
    void add(const Image& img);
    // Flushes the encoder and writes the trailer (moves moov to the front). Idempotent.
    void finish();

    const std::string& path() const;
    long long frames() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

struct MovieProbe {
    int frames = 0, w = 0, h = 0;
    double fps = 0;
    std::string codec;     // e.g. "h264"
    std::string pix_fmt;   // e.g. "yuv420p"
    bool bt709 = false;    // primaries, transfer and matrix all tagged BT.709
    bool moov_first = false; // faststart: the moov box comes before mdat
};

// A fragmented MP4 cut short (its writer killed in the middle of a fragment): cut back to its
// last whole fragment, so that it plays and decodes cleanly. Returns the bytes cut (0 when it
// was whole), -1 when it is no fragmented MP4 or cannot be mended. `fragments`, when given,
// gets the number of whole fragments (frames) kept: 0 for a film killed before its first,
// and for any MP4 without a moov box (nothing of it can play; returns 0 then, else -1).
long long repairFragmentedMovie(const std::string& path, long long* fragments = nullptr);

// Opens `path` with libavformat and decodes its best video stream, counting frames.
// Throws std::runtime_error naming the path and the cause.
MovieProbe probeMovie(const std::string& path);

} // namespace gs::render
