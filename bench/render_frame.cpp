// Micro-benchmark of the render path per frame, for 16384 disks at 1280x720 and 1920x1080:
// draw (scene + glFinish + readback), HUD and legend, PNG write, H.264 encode (x264 veryfast,
// CRF 23, 1 thread). Medians over repeats; frames/s = 1000 / median ms.
//   build/render/grainscope_bench_render [repeats=15]
//   build/render/grainscope_bench_render --dump DIR   one PNG per view of the bench frame, then exit
// LP_NUM_THREADS is left as the environment has it (unset: llvmpipe uses every core).
#include "render/gl_context.h"
#include "render/movie.h"
#include "render/png.h"
#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

using namespace gs::render;
using Clock = std::chrono::steady_clock;

namespace {

RenderSettings sized(int w, int h) {
    RenderSettings s;
    s.width = w, s.height = h;
    return s;
}

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

// 128 x 128 disks on a jittered square lattice (spacing 1, radii 0.40..0.50) between walls,
// contacts with the right and upper neighbours (20 % sliding), every per-disk field filled.
Frame makeFrame(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> U(0, 1);
    std::normal_distribution<float> G(0, 1);
    const int n = 128;
    Frame f;
    f.has_walls = true;
    f.x_left = 0, f.x_right = n, f.y_bottom = 0, f.y_top = n;
    f.title = "bench";
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            f.x.push_back(i + 0.5f + 0.05f * G(rng));
            f.y.push_back(j + 0.5f + 0.05f * G(rng));
            f.r.push_back(0.40f + 0.10f * U(rng));
            f.ke.push_back(std::pow(10.0f, -8 + 6 * U(rng)));
            f.vx.push_back(G(rng));
            f.vy.push_back(G(rng));
            f.rotation.push_back(0.1f * G(rng));
            f.dx.push_back(0.05f * G(rng));
            f.dy.push_back(0.05f * G(rng));
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = j * n + i;
            for (int b : {i + 1 < n ? a + 1 : -1, j + 1 < n ? a + n : -1}) {
                if (b < 0) continue;
                FrameContact c;
                c.i = a, c.j = b;
                c.px = 0.5f * (f.x[a] + f.x[b]), c.py = 0.5f * (f.y[a] + f.y[b]);
                c.fn = std::exp(G(rng));
                c.status = U(rng) < 0.2f;
                c.changed = U(rng) < 0.02f;
                f.contacts.push_back(c);
            }
        }
    f.boxes.nx = f.boxes.ny = 16;
    f.boxes.wx = f.boxes.wy = n / 16.0;
    for (int k = 0; k < 256; ++k) f.boxes.counts.push_back(static_cast<int>(40 * U(rng)));
    for (int k = 0; k < 2000; ++k) f.history.push_back({k / 2000.0f, 1000 * U(rng), U(rng)});
    f.f_over_f0 = 0.7, f.t = 12.5, f.strain = 0.01, f.ekin = 0.3;
    f.contacts_count = static_cast<long long>(f.contacts.size());
    return f;
}

} // namespace

int main(int argc, char** argv) {
    if (argc > 2 && std::string(argv[1]) == "--dump") {
        std::filesystem::create_directories(argv[2]);
        Renderer r(sized(1280, 720));
        const Frame f = makeFrame(1);
        for (View v : kAllViews)
            writePng((std::filesystem::path(argv[2]) / (std::string(viewName(v)) + ".png")).string(), r.draw(f, v));
        return 0;
    }
    const int reps = argc > 1 ? std::max(3, std::atoi(argv[1])) : 15;
    const char* lp = std::getenv("LP_NUM_THREADS");
    std::printf("# grainscope render micro-benchmark: 16384 disks, %d repeats, medians\n", reps);
    std::printf("# %s\n", probeGLInfo().summary().c_str());
    std::printf("# LP_NUM_THREADS=%s, x264 veryfast crf 23 threads 1\n", lp ? lp : "(unset)");
    std::vector<Frame> frames;
    for (unsigned k = 0; k < 8; ++k) frames.push_back(makeFrame(100 + k));
    const auto tmp = std::filesystem::temp_directory_path() / "grainscope_bench_render";
    std::filesystem::create_directories(tmp);

    for (auto [w, h] : {std::pair{1280, 720}, std::pair{1920, 1080}}) {
        std::printf("\n## %dx%d\n", w, h);
        std::printf("%-28s %9s %9s\n", "stage", "ms/frame", "frames/s");
        auto row = [](const std::string& name, double ms) { std::printf("%-28s %9.2f %9.1f\n", name.c_str(), ms, 1000 / ms); };
        RenderSettings bare = sized(w, h);
        bare.hud = bare.legend = false;
        Renderer plain(bare);
        for (View v : kAllViews) {
            std::vector<double> t;
            for (int r = 0; r < reps + 1; ++r) {
                const auto t0 = Clock::now();
                plain.draw(frames[r % frames.size()], v);
                if (r) t.push_back(msSince(t0)); // the first draw warms up
            }
            row("draw+readback " + std::string(viewName(v)), median(t));
        }
        Renderer full(sized(w, h));
        std::vector<double> total, overlay;
        for (int r = 0; r < reps + 1; ++r) {
            const auto t0 = Clock::now();
            full.draw(frames[r % frames.size()], View::Ke);
            if (r) total.push_back(msSince(t0)), overlay.push_back(full.lastTiming().overlay_ms);
        }
        row("HUD + legend (ImGui)", median(overlay));
        row("draw ke with HUD, total", median(total));

        std::vector<Image> imgs;
        for (const Frame& f : frames) imgs.push_back(full.draw(f, View::Ke));
        std::vector<double> png;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = Clock::now();
            writePng((tmp / "bench.png").string(), imgs[r % imgs.size()]);
            png.push_back(msSince(t0));
        }
        row("PNG write", median(png));
        double enc_ms = 0;
        {
            MovieWriter mw((tmp / "bench.mp4").string(), w, h, MovieSettings{});
            std::vector<double> enc;
            for (int r = 0; r < 3 * reps; ++r) {
                const auto t0 = Clock::now();
                mw.add(imgs[r % imgs.size()]);
                enc.push_back(msSince(t0));
            }
            const auto t0 = Clock::now();
            mw.finish();
            const double tail = msSince(t0);
            enc_ms = median(enc);
            row("encode (add, incl. swscale)", enc_ms);
            std::printf("%-28s %9.2f   (once per movie)\n", "  finish (flush lookahead)", tail);
        }
        row("ke + HUD + encode (serial)", median(total) + enc_ms);
    }
    std::filesystem::remove_all(tmp);
    return 0;
}
