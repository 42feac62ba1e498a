#include "hud.h"

#include "layout.h"

#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include <GL/gl.h>

#include <algorithm>
#include <cfloat>
#include <utility>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace gs::render {

std::vector<std::size_t> visibleTickLabels(const std::vector<float>& x, const std::vector<float>& width, float x0,
                                           float x1, float gap) {
    const std::size_t n = std::min(x.size(), width.size());
    auto left = [&](std::size_t k) { return std::clamp(x[k] - 0.5f * width[k], x0, std::max(x0, x1 - width[k])); };
    for (std::size_t stride = 1; stride <= n; ++stride) {
        std::vector<std::size_t> kept;
        for (std::size_t m = 0; m * stride < n; ++m) kept.push_back(n - 1 - m * stride);
        std::reverse(kept.begin(), kept.end());
        bool fits = true;
        for (std::size_t q = 1; q < kept.size() && fits; ++q)
            fits = left(kept[q]) >= left(kept[q - 1]) + width[kept[q - 1]] + gap;
        if (fits) return kept;
    }
    return n ? std::vector<std::size_t>{n - 1} : std::vector<std::size_t>{};
}

namespace {

std::mutex& imguiMutex() {
    static std::mutex m;
    return m;
}

ImU32 col(Rgb8 c, int a = 255) { return IM_COL32(c.r, c.g, c.b, a); }

constexpr ImGuiWindowFlags kOverlayFlags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                                           ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoInputs |
                                           ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav |
                                           ImGuiWindowFlags_NoBringToFrontOnFocus;

// The window sits 1 px inside its region, so that the antialiased fringe of its border stays in
// the region whatever the rasteriser's rounding at the scissor edge (softpipe leaked a pixel).
bool beginOverlay(const char* name, const PixelRect& r) {
    ImGui::SetNextWindowPos(ImVec2(static_cast<float>(r.x0 + 1), static_cast<float>(r.y0 + 1)), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(static_cast<float>(r.width() - 2), static_cast<float>(r.height() - 2)),
                             ImGuiCond_Always);
    return ImGui::Begin(name, nullptr, kOverlayFlags);
}

// What the draw wrote, for Hud::lastText.
struct Writer {
    std::vector<TextBox>* boxes;
    PixelRect region;
    void record(ImVec2 a, ImVec2 b, const std::string& text) const {
        if (boxes) boxes->push_back({a.x, a.y, b.x, b.y, region, text});
    }
    // A wrapped line of text at the cursor (wrapping at the window's content edge).
    void text(const std::string& t) const {
        ImGui::TextWrapped("%s", t.c_str());
        record(ImGui::GetItemRectMin(), ImGui::GetItemRectMax(), t);
    }
    void addText(ImDrawList* dl, ImVec2 at, ImU32 c, const std::string& t) const {
        dl->AddText(at, c, t.c_str());
        const ImVec2 sz = ImGui::CalcTextSize(t.c_str());
        record(at, ImVec2(at.x + sz.x, at.y + sz.y), t);
    }
};

// A small line plot of one HudPoint field against f/f0, with a cursor at `cursor`; `log`: the
// field's log10 over the 6 decades below its largest value (smaller ones at the bottom).
void plot(const Writer& wr, const char* label, const std::vector<HudPoint>& h, float HudPoint::*field, double cursor,
          float width, float height, bool log) {
    wr.text(label);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 p0 = ImGui::GetCursorScreenPos();
    const ImVec2 p1(p0.x + width, p0.y + height);
    ImGui::Dummy(ImVec2(width, height));
    dl->AddRectFilled(p0, p1, IM_COL32(255, 255, 255, 255));
    dl->AddRect(p0, p1, IM_COL32(120, 120, 120, 255));
    if (h.empty()) return;
    float top = 0;
    for (const HudPoint& p : h) top = std::max(top, p.*field);
    const double floor = log && top > 0 ? top * 1e-6 : 0;
    auto value = [&](float v) { return log ? std::log10(std::max<double>(v, floor > 0 ? floor : 1e-300)) : v; };
    double x_lo = h.front().f_over_f0, x_hi = x_lo, y_lo = value(h.front().*field), y_hi = y_lo;
    for (const HudPoint& p : h) {
        x_lo = std::min<double>(x_lo, p.f_over_f0);
        x_hi = std::max<double>(x_hi, p.f_over_f0);
        y_lo = std::min(y_lo, value(p.*field));
        y_hi = std::max(y_hi, value(p.*field));
    }
    if (!log) y_lo = std::min(y_lo, 0.0);
    x_lo = std::min(x_lo, cursor);
    x_hi = std::max(x_hi, cursor);
    if (!(x_hi > x_lo)) x_hi = x_lo + 1;
    if (!(y_hi > y_lo)) y_hi = y_lo + 1;
    auto X = [&](double x) { return p0.x + 2 + static_cast<float>((x - x_lo) / (x_hi - x_lo)) * (width - 4); };
    auto Y = [&](double y) { return p1.y - 2 - static_cast<float>((y - y_lo) / (y_hi - y_lo)) * (height - 4); };
    // At most ~2 points per pixel: decimate long histories.
    const std::size_t stride = std::max<std::size_t>(1, h.size() / static_cast<std::size_t>(2 * width));
    static thread_local std::vector<ImVec2> pts;
    pts.clear();
    for (std::size_t i = 0; i < h.size(); i += stride) pts.emplace_back(X(h[i].f_over_f0), Y(value(h[i].*field)));
    if ((h.size() - 1) % stride) pts.emplace_back(X(h.back().f_over_f0), Y(value(h.back().*field)));
    dl->PushClipRect(p0, p1, true);
    if (pts.size() >= 2) dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(20, 60, 160, 255), 0, 1.5f);
    const float cx = X(cursor);
    dl->AddLine(ImVec2(cx, p0.y), ImVec2(cx, p1.y), IM_COL32(200, 30, 30, 255), 1.0f);
    char buf[32];
    if (log) std::snprintf(buf, sizeof buf, "1e%+d", static_cast<int>(std::floor(y_hi)));
    else std::snprintf(buf, sizeof buf, "%.3g", y_hi);
    wr.addText(dl, ImVec2(p0.x + 3, p0.y + 1), IM_COL32(90, 90, 90, 255), buf);
    if (log) {
        std::snprintf(buf, sizeof buf, "1e%+d", static_cast<int>(std::ceil(y_lo)));
        const float lh = ImGui::GetTextLineHeight();
        if (height >= 2 * lh + 4) wr.addText(dl, ImVec2(p0.x + 3, p1.y - 1 - lh), IM_COL32(90, 90, 90, 255), buf);
    }
    dl->PopClipRect();
}

void drawLegend(const Legend& L, const PixelRect& r, std::vector<TextBox>* boxes) {
    if (!beginOverlay("##legend", r)) {
        ImGui::End();
        return;
    }
    const Writer wr{boxes, r};
    const float u = ImGui::GetFontSize() / 13.0f;
    if (!L.title.empty()) wr.text(L.title);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const float w = ImGui::GetContentRegionAvail().x;
    if (L.has_bar) {
        const ImVec2 p0 = ImGui::GetCursorScreenPos();
        const float bh = 12 * u;
        constexpr int kSegments = 48;
        for (int k = 0; k < kSegments; ++k) {
            const double t0 = static_cast<double>(k) / kSegments, t1 = static_cast<double>(k + 1) / kSegments;
            const ImU32 c0 = col(colormap(L.map, t0)), c1 = col(colormap(L.map, t1));
            dl->AddRectFilledMultiColor(ImVec2(p0.x + static_cast<float>(t0) * w, p0.y),
                                        ImVec2(p0.x + static_cast<float>(t1) * w, p0.y + bh), c0, c1, c1, c0);
        }
        dl->AddRect(p0, ImVec2(p0.x + w, p0.y + bh), IM_COL32(80, 80, 80, 255));
        const float ty = p0.y + bh;
        std::vector<float> xs, tws;
        for (const LegendTick& t : L.ticks) {
            const float x = p0.x + static_cast<float>(std::clamp(t.t, 0.0, 1.0)) * w;
            dl->AddLine(ImVec2(x, ty), ImVec2(x, ty + 3 * u), IM_COL32(40, 40, 40, 255));
            xs.push_back(x);
            tws.push_back(ImGui::CalcTextSize(t.label.c_str()).x);
        }
        // Only the labels that fit side by side (every k-th, the largest value always).
        for (std::size_t k : visibleTickLabels(xs, tws, p0.x, p0.x + w, 6.0f * u)) {
            const float lx = std::clamp(xs[k] - 0.5f * tws[k], p0.x, std::max(p0.x, p0.x + w - tws[k]));
            wr.addText(dl, ImVec2(lx, ty + 3 * u), IM_COL32(20, 20, 20, 255), L.ticks[k].label);
        }
        ImGui::Dummy(ImVec2(w, bh + 3 * u + ImGui::GetTextLineHeight()));
    }
    for (const LegendSwatch& s : L.swatches) {
        const ImVec2 p = ImGui::GetCursorScreenPos();
        const float lh = ImGui::GetTextLineHeight();
        const float box = std::clamp(s.shape == LegendSwatch::Shape::Arrow ? s.size_px : 14.0f * u, 14.0f * u, 0.4f * w);
        const ImVec2 c(p.x + 0.5f * box, p.y + 0.5f * lh);
        switch (s.shape) {
        case LegendSwatch::Shape::Disk:
            dl->AddCircleFilled(c, std::clamp(s.size_px, 2.0f, 0.5f * lh), col(s.color));
            dl->AddCircle(c, std::clamp(s.size_px, 2.0f, 0.5f * lh), IM_COL32(120, 120, 120, 255));
            break;
        case LegendSwatch::Shape::Ring:
            dl->AddCircle(c, std::clamp(s.size_px, 2.0f, 0.5f * lh), col(s.color), 0, 2.5f * u);
            break;
        case LegendSwatch::Shape::Line:
            dl->AddLine(ImVec2(p.x, c.y), ImVec2(p.x + box, c.y), col(s.color), std::clamp(s.size_px, 1.0f, lh));
            break;
        case LegendSwatch::Shape::Arrow: {
            const float len = std::min(s.size_px, box), head = std::min(0.45f * lh, std::max(4.0f * u, 0.3f * len));
            const ImVec2 a(p.x, c.y), b(p.x + len, c.y);
            dl->AddLine(a, ImVec2(b.x - 0.8f * head, b.y), col(s.color), 1.5f * u);
            dl->AddTriangleFilled(b, ImVec2(b.x - head, b.y - 0.6f * head), ImVec2(b.x - head, b.y + 0.6f * head),
                                  col(s.color));
            break;
        }
        }
        ImGui::Dummy(ImVec2(box, lh));
        ImGui::SameLine();
        wr.text(s.label);
    }
    for (const std::string& n : L.notes) wr.text(n);
    ImGui::End();
}

void drawPanel(const Frame& f, View v, const PixelRect& r, float plot_h, std::vector<TextBox>* boxes) {
    if (!beginOverlay("##hud", r)) {
        ImGui::End();
        return;
    }
    const Writer wr{boxes, r};
    const std::string view = f.view_label.empty() ? std::string(viewName(v)) : f.view_label;
    for (const std::string& line : hudLines(f, view)) wr.text(line);
    if (!f.notes.empty()) {
        ImGui::Separator();
        for (const std::string& line : f.notes) wr.text(line);
    }
    if (plot_h != 0) {
        const float w = ImGui::GetContentRegionAvail().x;
        const float labels = 2 * ImGui::GetTextLineHeightWithSpacing() + 2 * ImGui::GetStyle().ItemSpacing.y;
        const float ph = plot_h > 0 ? plot_h : std::max(16.0f, 0.5f * (ImGui::GetContentRegionAvail().y - labels));
        plot(wr, "M_s vs f/f0", f.history, &HudPoint::sliding, f.f_over_f0, w, ph, false);
        plot(wr, "log E_kin vs f/f0", f.history, &HudPoint::ekin, f.f_over_f0, w, ph, true);
    }
    ImGui::End();
}

} // namespace

struct Hud::Impl {
    ImGuiContext* ctx = nullptr;
    int w = 0, h = 0;
    std::vector<TextBox> boxes; // of the last draw
    // The user's input as ImGui last saw it (ui.h): applied to ImGuiIO before each ImGui frame.
    ImVec2 mouse{-FLT_MAX, -FLT_MAX};
    bool mouse_down[3] = {false, false, false};
    bool keys[kKeyCount] = {};
    bool ctrl = false, shift = false, alt = false;

    // Feeds `ui`'s events into ImGui: each change of a button or key that already changed in
    // this batch, and a move after a press or release, first end the frame in progress (built,
    // not drawn), so a click spans frames and a drag starts where the button went down.
    void feed(UiLayer& ui) {
        ImGuiIO& io = ImGui::GetIO();
        bool changed[3] = {false, false, false};
        bool key_changed[kKeyCount] = {};
        auto apply = [&] {
            io.MousePos = mouse;
            for (int b = 0; b < 3; ++b) io.MouseDown[b] = mouse_down[b];
            for (int k = 0; k < kKeyCount; ++k) io.KeysDown[k] = keys[k];
            io.KeyCtrl = ctrl;
            io.KeyShift = shift;
            io.KeyAlt = alt;
        };
        auto flush = [&] {
            apply();
            io.DeltaTime = 1.0f / 120.0f;
            ImGui::NewFrame();
            if (ui.build) ui.build();
            ImGui::EndFrame();
            io.MouseWheel = 0;
            std::fill(changed, changed + 3, false);
            std::fill(key_changed, key_changed + kKeyCount, false);
        };
        for (const UiEvent& e : ui.events) {
            switch (e.kind) {
            case UiEvent::Kind::Move:
            case UiEvent::Kind::Leave:
                // A press or release is seen where it happened: the frame with it ends before the pointer moves on.
                if (changed[0] || changed[1] || changed[2]) flush();
                mouse = e.kind == UiEvent::Kind::Move ? ImVec2(e.x, e.y) : ImVec2(-FLT_MAX, -FLT_MAX);
                break;
            case UiEvent::Kind::Down:
            case UiEvent::Kind::Up: {
                if (e.button < 0 || e.button > 2) break;
                if (changed[e.button]) flush();
                mouse_down[e.button] = e.kind == UiEvent::Kind::Down;
                changed[e.button] = true;
                ctrl = e.ctrl, shift = e.shift, alt = e.alt;
                break;
            }
            case UiEvent::Kind::Wheel:
                io.MouseWheel += e.wheel;
                ctrl = e.ctrl, shift = e.shift, alt = e.alt;
                break;
            case UiEvent::Kind::Key:
                if (e.key <= kKeyNone || e.key >= kKeyCount) break;
                if (key_changed[e.key]) flush();
                keys[e.key] = e.down;
                key_changed[e.key] = true;
                ctrl = e.ctrl, shift = e.shift, alt = e.alt;
                break;
            case UiEvent::Kind::Char:
                if (e.ch) io.AddInputCharacter(e.ch);
                break;
            }
        }
        ui.events.clear();
        apply();
    }
};

Hud::Hud(int width, int height, float scale) : impl_(std::make_unique<Impl>()) {
    std::lock_guard lock(imguiMutex());
    impl_->w = width;
    impl_->h = height;
    impl_->ctx = ImGui::CreateContext();
    ImGui::SetCurrentContext(impl_->ctx);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.LogFilename = nullptr;
    io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
    ImGui::StyleColorsLight();
    ImGuiStyle& st = ImGui::GetStyle();
    st.WindowRounding = 0;
    st.WindowBorderSize = 1;
    st.WindowPadding = ImVec2(6, 5);
    st.ItemSpacing = ImVec2(4, 3);
    st.Colors[ImGuiCol_WindowBg] = ImVec4(1, 1, 1, 0.88f);
    // The text and every spacing scale with the image (layout.h, UiMetrics): the default font
    // rasterised at 13 u pixels rather than a bitmap stretched.
    scale = std::max(1.0f, scale);
    st.ScaleAllSizes(scale);
    ImFontConfig font;
    font.SizePixels = 13.0f * scale;
    io.Fonts->AddFontDefault(&font);
    st.Colors[ImGuiCol_Border] = ImVec4(0.4f, 0.4f, 0.4f, 1);
    const std::pair<ImGuiKey, UiKey> keymap[] = {
        {ImGuiKey_Tab, kKeyTab},         {ImGuiKey_LeftArrow, kKeyLeft},   {ImGuiKey_RightArrow, kKeyRight},
        {ImGuiKey_UpArrow, kKeyUp},      {ImGuiKey_DownArrow, kKeyDown},   {ImGuiKey_PageUp, kKeyPageUp},
        {ImGuiKey_PageDown, kKeyPageDown}, {ImGuiKey_Home, kKeyHome},      {ImGuiKey_End, kKeyEnd},
        {ImGuiKey_Insert, kKeyInsert},   {ImGuiKey_Delete, kKeyDelete},    {ImGuiKey_Backspace, kKeyBackspace},
        {ImGuiKey_Space, kKeySpace},     {ImGuiKey_Enter, kKeyEnter},      {ImGuiKey_Escape, kKeyEscape},
        {ImGuiKey_A, kKeyA},             {ImGuiKey_C, kKeyC},              {ImGuiKey_V, kKeyV},
        {ImGuiKey_X, kKeyX},             {ImGuiKey_Y, kKeyY},              {ImGuiKey_Z, kKeyZ}};
    for (const auto& [imgui_key, ui_key] : keymap) io.KeyMap[imgui_key] = ui_key;
    if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
        ImGui::DestroyContext(impl_->ctx);
        throw std::runtime_error("HUD: ImGui OpenGL3 backend failed to initialise");
    }
}

Hud::~Hud() {
    std::lock_guard lock(imguiMutex());
    ImGui::SetCurrentContext(impl_->ctx);
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext(impl_->ctx);
}

void Hud::draw(const Frame& f, View v, const Legend* legend, const FrameLayout& layout, UiLayer* ui) {
    std::lock_guard lock(imguiMutex());
    ImGui::SetCurrentContext(impl_->ctx);
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(impl_->w), static_cast<float>(impl_->h));
    io.IniFilename = nullptr;
    ImGui_ImplOpenGL3_NewFrame();
    if (ui) impl_->feed(*ui);
    io.DeltaTime = ui ? std::max(ui->dt, 1e-4f) : 1.0f / 30.0f;
    ImGui::NewFrame();
    impl_->boxes.clear();
    if (layout.hud.height() > 0) drawPanel(f, v, layout.hud, layout.hud_plot, &impl_->boxes);
    if (legend && layout.legend.height() > 0) drawLegend(*legend, fitLegend(*legend, layout), &impl_->boxes);
    if (ui && ui->build) ui->build();
    ImGui::Render();
    io.MouseWheel = 0;
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

const std::vector<TextBox>& Hud::lastText() const { return impl_->boxes; }

} // namespace gs::render
