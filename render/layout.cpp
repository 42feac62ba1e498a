#include "layout.h"

#include "mapping.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gs::render {

namespace {

// The longest view name the HUD shows (views.h): the layout does not depend on the view.
constexpr const char* kLongestView = "displacement";

std::string format(const char* fmt, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

std::string formatInt(const char* fmt, long long v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

// An item of k wrapped lines and the spacing under it (ImGui: k font heights, then ItemSpacing.y).
float item(int lines, const UiMetrics& ui) { return static_cast<float>(lines) * ui.font + (ui.line - ui.font); }

// The text width inside an overlay of this width: ImGui's window sits 1 px inside its region.
float innerWidth(float region_width, const UiMetrics& ui) { return region_width - 2 - 2 * ui.pad_x; }

// The old fixed regions, kept for the workbench's columns (Arrangement::Inset).
PixelRect insetHud(int width, int height) {
    const int w = std::min(std::clamp(static_cast<int>(0.3 * width), 220, 340), width / 2);
    const int h = std::max(0, std::min(300, height - 16));
    return {8, 8, 8 + w, 8 + h};
}

PixelRect insetLegend(int width, int height) {
    const int w = std::min(std::clamp(static_cast<int>(0.25 * width), 170, 290), width / 2);
    const int h = std::max(0, std::min(100, height - 16));
    return {width - 8 - w, 8, width - 8, 8 + h};
}

} // namespace

UiMetrics uiMetrics(int width, int height) {
    UiMetrics m;
    const float u = std::max(1.0f, static_cast<float>(std::min(width, height)) / 720.0f);
    m.u = u;
    m.font = 13 * u;
    m.advance = 7 * u;
    m.line = 16 * u;
    m.pad_x = 6 * u;
    m.pad_y = 5 * u;
    m.margin = 8 * u;
    m.bar = 12 * u;
    return m;
}

int wrappedLines(const std::string& text, float width, const UiMetrics& ui) {
    const int per_line = std::max(1, static_cast<int>(std::floor(width / ui.advance + 1e-4f)));
    int lines = 1, used = 0;
    std::size_t k = 0;
    while (k < text.size()) {
        if (text[k] == ' ') {
            ++k;
            continue;
        }
        std::size_t e = text.find(' ', k);
        if (e == std::string::npos) e = text.size();
        int word = static_cast<int>(e - k);
        if (used > 0 && used + 1 + word <= per_line) {
            used += 1 + word;
        } else {
            if (used > 0) ++lines;
            // A word longer than a line is broken where the line ends.
            while (word > per_line) {
                word -= per_line;
                ++lines;
            }
            used = word;
        }
        k = e;
    }
    return lines;
}

std::vector<std::string> hudLines(const Frame& f, const std::string& view) {
    std::vector<std::string> out;
    if (!f.title.empty()) out.push_back(f.title);
    out.push_back("[" + view + "]");
    out.push_back(format("t = %.6g", f.t));
    out.push_back(formatInt("step %lld", static_cast<long long>(f.step)));
    out.push_back(format("f/f0 = %.4f", f.f_over_f0));
    out.push_back(format("strain = %.4g", f.strain));
    if (f.contacts_known) {
        out.push_back(formatInt("M_s = %lld", static_cast<long long>(f.sliding_count)));
        out.push_back(formatInt("contacts = %lld", static_cast<long long>(f.contacts_count)));
    } else {
        out.push_back("M_s = n/a");
        out.push_back("contacts = n/a (not stored)");
    }
    out.push_back(format("E_kin = %.4e", f.ekin));
    return out;
}

float hudPlotHeight(float width, const UiMetrics& ui) {
    return std::clamp(0.45f * innerWidth(width, ui), 36 * ui.u, 110 * ui.u);
}

float hudHeight(const Frame& f, const std::string& view, float width, const UiMetrics& ui, bool plots) {
    const float w = innerWidth(width, ui);
    float h = 2 * ui.pad_y + 2;
    for (const std::string& s : hudLines(f, view)) h += item(wrappedLines(s, w, ui), ui);
    if (!f.notes.empty()) {
        h += 1 + (ui.line - ui.font); // the separator
        for (const std::string& s : f.notes) h += item(wrappedLines(s, w, ui), ui);
    }
    if (plots) h += 2 * (item(1, ui) + hudPlotHeight(width, ui) + (ui.line - ui.font));
    return h;
}

float legendHeight(const Legend& L, float width, const UiMetrics& ui) {
    const float w = innerWidth(width, ui);
    float h = 2 * ui.pad_y + 2;
    if (!L.title.empty()) h += item(wrappedLines(L.title, w, ui), ui);
    if (L.has_bar) h += ui.bar + 3 * ui.u + item(1, ui);
    const float box = 14 * ui.u, gap = 4 * ui.u;
    for (const LegendSwatch& s : L.swatches) {
        const float sw = std::clamp(s.shape == LegendSwatch::Shape::Arrow ? s.size_px : box, box, 0.4f * w);
        h += item(wrappedLines(s.label, w - sw - gap, ui), ui);
    }
    for (const std::string& n : L.notes) h += item(wrappedLines(n, w, ui), ui);
    return h;
}

const char* arrangementName(Arrangement a) {
    switch (a) {
    case Arrangement::Bare: return "bare";
    case Arrangement::Columns: return "columns";
    case Arrangement::Column: return "column";
    case Arrangement::Inset: return "inset";
    }
    return "?";
}

FrameLayout frameLayout(const Frame& f, const RenderSettings& s) {
    FrameLayout L;
    const int W = s.width, H = s.height;
    L.picture = {0, 0, W, H};
    double ww, wh;
    if (s.has_zoom) {
        ww = s.zx1 - s.zx0, wh = s.zy1 - s.zy0;
    } else {
        const WorldRect v = fullView(f);
        ww = v.x1 - v.x0, wh = v.y1 - v.y0;
    }
    if (!(ww > 0) || !(wh > 0)) ww = wh = 1; // an empty zoom: worldToPixel says so
    auto scaleIn = [&](const PixelRect& r) { return std::min(r.width() / ww, r.height() / wh); };

    if (s.inset_left > 0 || s.inset_right > 0) { // the workbench's columns, its own pixel sizes
        L.arrangement = Arrangement::Inset;
        L.ui = uiMetrics(720, 720);
        if (W - s.inset_left - s.inset_right >= 16 && s.inset_left >= 0 && s.inset_right >= 0)
            L.picture = {s.inset_left, 0, W - s.inset_right, H};
        if (s.hud) L.hud = insetHud(W, H);
        L.hud_plot = -1;
        if (s.legend) L.legend = insetLegend(W, H);
        return L;
    }
    L.ui = uiMetrics(W, H);
    if (!s.hud && !s.legend) return L;

    const UiMetrics& ui = L.ui;
    const std::string view = f.view_label.size() > std::char_traits<char>::length(kLongestView) ? f.view_label
                                                                                                  : kLongestView;
    const int m = static_cast<int>(std::lround(ui.margin));
    const double bare = scaleIn(L.picture);
    const double packing_w = bare * ww;
    const int min_col = static_cast<int>(std::lround(150 * ui.u)), max_col = static_cast<int>(std::lround(260 * ui.u));
    // The HUD in a column of width cw from the top, with its plots where they fit.
    auto hudIn = [&](FrameLayout& into, int x0, int cw) {
        const float w = static_cast<float>(cw);
        const int h = static_cast<int>(std::ceil(hudHeight(f, view, w, ui, true)));
        const int h_text = static_cast<int>(std::ceil(hudHeight(f, view, w, ui, false)));
        const int room = std::max(0, H - 2 * m);
        into.hud = PixelRect{x0, m, x0 + cw, m + std::min(room, h <= room ? h : h_text)};
        into.hud_plot = h <= room ? hudPlotHeight(w, ui) : 0;
    };

    // Columns: the HUD at the left, the legend at the right, each as wide as the room the
    // packing leaves beside it (at least 150 u, at most 260 u).
    FrameLayout cols = L;
    cols.arrangement = Arrangement::Columns;
    {
        const int sides = (s.hud ? 1 : 0) + (s.legend ? 1 : 0);
        const int side = static_cast<int>((W - packing_w) / sides) - 2 * m;
        const int cw = std::clamp(side, min_col, max_col);
        const int left = s.hud ? m + cw + m : 0, right = s.legend ? W - (m + cw + m) : W;
        cols.picture = {left, 0, std::max(left, right), H};
        if (s.hud) hudIn(cols, m, cw);
        if (s.legend) cols.legend = {W - m - cw, m, W - m, H - m};
    }
    // Column: both at the left, the legend under the HUD.
    FrameLayout col = L;
    col.arrangement = Arrangement::Column;
    bool col_fits = s.hud && s.legend;
    if (col_fits) {
        const int side = static_cast<int>(W - packing_w) - 3 * m;
        const int cw = std::clamp(side, min_col, max_col);
        col.picture = {m + cw + m, 0, std::max(m + cw + m, W), H};
        hudIn(col, m, cw);
        col.legend = {m, col.hud.y1 + m, m + cw, H - m};
        col_fits = col.legend.height() >= 9 * ui.line; // a legend's usual 7 lines, wrapped
    }
    FrameLayout best = cols;
    if (col_fits && scaleIn(col.picture) > scaleIn(cols.picture)) best = col;
    if (!(scaleIn(best.picture) >= 0.35 * bare)) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "at %dx%d the HUD and the legend leave the packing no room; they are left out (640x360 or "
                      "larger keeps them)",
                      W, H);
        L.dropped = buf;
        return L;
    }
    return best;
}

PixelRect fitLegend(const Legend& legend, const FrameLayout& layout) {
    PixelRect r = layout.legend;
    if (layout.arrangement == Arrangement::Inset || r.height() <= 0) return r;
    const int h = static_cast<int>(std::ceil(legendHeight(legend, static_cast<float>(r.width()), layout.ui) + 0.25f * layout.ui.line));
    r.y1 = std::min(r.y1, r.y0 + h);
    return r;
}

} // namespace gs::render
