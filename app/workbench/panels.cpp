#include "panels.h"

#include "engine/observables.h"
#include "render/views.h"

#include <fmt/format.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace gs::workbench {

using json = nlohmann::json;

namespace {

constexpr ImGuiWindowFlags kPanelFlags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                         ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing;

bool beginPanel(const char* name, float x, float y, float w, float h) {
    ImGui::SetNextWindowPos(ImVec2(x, y), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(w, h), ImGuiCond_Always);
    ImGui::SetNextWindowBgAlpha(0.9f);
    return ImGui::Begin(name, nullptr, kPanelFlags);
}

// The world point of pixel (px, py) under mapping m.
ImVec2 toWorld(const render::Mapping& m, float px, float py) {
    return ImVec2(static_cast<float>(m.wx0 + (px - m.ox) / m.scale), static_cast<float>(m.wy1 - (py - m.oy) / m.scale));
}

std::string zoomLine(double x0, double y0, double x1, double y1) {
    return fmt::format("zoom {:.6g} {:.6g} {:.6g} {:.6g}", x0, y0, x1, y1);
}

} // namespace

int panelInset(int width) {
    constexpr int kColumn = 340, kMargin = 8, kInset = kColumn + 2 * kMargin, kMinPacking = 320;
    return width - 2 * kInset >= kMinPacking ? kInset : 0;
}

void Panels::post(const std::string& line) { hub_.post(line, tag_); }

bool Panels::begin(const char* name, float x, float y, float w, float fallback, float max_h) {
    const auto it = content_h_.find(name);
    const float h = std::max(40.0f, std::min(max_h, it == content_h_.end() ? fallback : it->second));
    return beginPanel(name, x, y, w, h);
}

void Panels::markPanel(const char* name) {
    const ImVec2 pos = ImGui::GetWindowPos(), size = ImGui::GetWindowSize();
    widgets_[std::string("panel_") + name] = {pos.x, pos.y, pos.x + size.x, pos.y + size.y};
}

float Panels::end(const char* name) {
    const ImVec2 pos = ImGui::GetWindowPos(), size = ImGui::GetWindowSize();
    if (!ImGui::IsWindowCollapsed()) {
        // The content's bottom (the cursor is past the last item's spacing) and the window's padding.
        const float want = ImGui::GetCursorPosY() - ImGui::GetStyle().ItemSpacing.y + ImGui::GetStyle().WindowPadding.y;
        float& known = content_h_[name];
        if (std::abs(want - known) > 0.5f) {
            known = want;
            relayout_ = true;
        }
    }
    markPanel(name);
    ImGui::End();
    return pos.y + size.y;
}

void Panels::mark(const char* name) {
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    widgets_[name] = {a.x, a.y, b.x, b.y};
}

void Panels::build(const Published& p, const render::Mapping& m, const render::Mapping& full, int width, int height,
                   std::uint64_t tag) {
    tag_ = tag;
    const float W = static_cast<float>(width), H = static_cast<float>(height);
    const float col = 340, gap = 6, left = 8, right = W - 8 - col;
    area_x0_ = static_cast<float>(panelInset(width));
    area_x1_ = W - area_x0_;
    // Left column under the HUD (render/layout.h, Arrangement::Inset: 8 .. 308), right column under the legend
    // (8 .. 108); each panel as high as its content, the plot and the session's log take the rest.
    float y = 316;
    y = transport(p, left, y, col, 260) + gap;
    y = timeline(p, left, y, col, 140) + gap;
    plots(p, left, y, col, std::max(80.0f, H - 8 - y));
    y = 116;
    y = viewPanel(p, right, y, col, 180) + gap;
    y = inspector(p, right, y, col, std::max(120.0f, H - 8 - y - 100 - 160 - 2 * gap)) + gap;
    y = parameters(p, right, y, col, 100 + std::max(0.0f, H - 900) / 3) + gap;
    sessionPanel(p, right, y, col, std::max(120.0f, H - 8 - y));
    scene(p, m, full, width, height);
    std::lock_guard lock(hub_.m);
    hub_.widgets = widgets_;
}

float Panels::transport(const Published& p, float x, float y, float w, float max_h) {
    if (begin("Transport", x, y, w, 150, max_h)) {
        bool playing, chunk;
        long long speed;
        {
            std::lock_guard lock(hub_.m);
            playing = hub_.playing;
            chunk = hub_.play_chunk;
            speed = hub_.speed;
        }
        if (ImGui::Button(playing ? "Pause" : "Play")) post(playing ? ":pause" : ":play");
        mark(playing ? "pause" : "play");
        mark("play_pause");
        ImGui::SameLine();
        if (ImGui::Button("Step")) post(fmt::format("step {}", std::max(1, std::atoi(steps_))));
        mark("step");
        ImGui::SameLine();
        ImGui::SetNextItemWidth(70);
        ImGui::InputText("steps", steps_, sizeof steps_, ImGuiInputTextFlags_CharsDecimal);
        mark("steps_input");
        int sp = static_cast<int>(speed);
        ImGui::SetNextItemWidth(w - 110);
        if (ImGui::SliderInt("steps/frame", &sp, 1, 20000, "%d", ImGuiSliderFlags_Logarithmic) && sp != speed)
            post(fmt::format(":speed {}", sp));
        mark("speed");
        ImGui::SetNextItemWidth(w - 70);
        const bool enter = ImGui::InputText("##until", until_, sizeof until_, ImGuiInputTextFlags_EnterReturnsTrue);
        mark("until_input");
        ImGui::SameLine();
        if (ImGui::Button("until") || enter) post(std::string("until ") + until_);
        mark("until_go");
        if (ImGui::Button("until precursor")) post("until precursor");
        mark("until_precursor");
        ImGui::SameLine();
        if (ImGui::Button("until failure")) post("until failure");
        mark("until_failure");
        ImGui::TextWrapped("%s%s",
                           p.busy.empty() ? (playing ? (p.replaying ? "replaying: " : "playing: ")
                                                     : chunk ? "pausing: " : "paused: ")
                                          : "running: ",
                           p.busy.empty() ? p.where.c_str() : p.busy.c_str());
        if (!p.note.empty()) {
            ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.25f, 0.0f, 1));
            ImGui::TextWrapped("%s", p.note.c_str());
            ImGui::PopStyleColor();
            mark("note");
        }
    }
    return end("Transport");
}

float Panels::timeline(const Published& p, float x, float y, float w, float max_h) {
    if (begin("Timeline", x, y, w, 104, max_h)) {
        const double t0 = p.snapshot_t.empty() ? 0.0 : std::min(p.snapshot_t.front(), p.t);
        const double t1 = std::max(p.snapshot_t.empty() ? p.t : std::max(p.snapshot_t.back(), p.t), t0 + 1e-9);
        float v = timeline_t_ >= 0 ? timeline_t_ : static_cast<float>(p.t);
        ImGui::SetNextItemWidth(w - 16);
        ImGui::SliderFloat("##timeline", &v, static_cast<float>(t0), static_cast<float>(t1), "t = %.4f");
        mark("timeline");
        const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
        if (ImGui::IsItemActive()) timeline_t_ = v;
        if (ImGui::IsItemDeactivatedAfterEdit() || (ImGui::IsItemDeactivated() && timeline_t_ >= 0)) {
            if (!p.snapshot_t.empty()) post(fmt::format("goto t={:.9g}", timeline_t_ >= 0 ? timeline_t_ : v));
            timeline_t_ = -1;
        }
        // Marks under the slider: snapshots (grey), precursors (orange), failure (red), now (blue).
        ImDrawList* dl = ImGui::GetWindowDrawList();
        auto X = [&](double t) { return a.x + static_cast<float>((t - t0) / (t1 - t0)) * (b.x - a.x); };
        const float ym = b.y + 3;
        for (double t : p.snapshot_t) dl->AddLine(ImVec2(X(t), ym), ImVec2(X(t), ym + 5), IM_COL32(120, 120, 120, 255));
        if (p.events.contains("precursors"))
            for (const auto& e : p.events["precursors"])
                dl->AddTriangleFilled(ImVec2(X(e["t_start"].get<double>()), ym + 5),
                                      ImVec2(X(e["t_start"].get<double>()) - 4, ym + 12),
                                      ImVec2(X(e["t_start"].get<double>()) + 4, ym + 12), IM_COL32(230, 130, 0, 255));
        if (p.events.contains("failure")) {
            const float fx = X(p.events["failure"]["t"].get<double>());
            dl->AddRectFilled(ImVec2(fx - 2, ym), ImVec2(fx + 2, ym + 12), IM_COL32(200, 20, 20, 255));
        }
        dl->AddLine(ImVec2(X(p.t), a.y), ImVec2(X(p.t), ym + 12), IM_COL32(20, 60, 200, 255), 2);
        ImGui::Dummy(ImVec2(w - 16, 14));
        if (ImGui::Button("< prev")) post("prev");
        mark("prev");
        ImGui::SameLine();
        if (ImGui::Button("next >")) post("next");
        mark("next");
        ImGui::SameLine();
        ImGui::Text("%zu snapshots, %zu precursors", p.snapshot_t.size(),
                    p.events.contains("precursors") ? p.events["precursors"].size() : std::size_t(0));
    }
    return end("Timeline");
}

void Panels::plots(const Published& p, float x, float y, float w, float h) {
    if (beginPanel("Plot", x, y, w, h)) {
        const auto& names = sampleNames();
        if (series_choice_ < 0) {
            const auto it = std::find(names.begin(), names.end(), p.series_name);
            series_choice_ = it == names.end() ? 0 : static_cast<int>(it - names.begin());
        }
        ImGui::SetNextItemWidth(w - 60);
        if (ImGui::BeginCombo("series", names[series_choice_].c_str())) {
            for (int k = 0; k < static_cast<int>(names.size()); ++k)
                if (ImGui::Selectable(names[k].c_str(), k == series_choice_)) {
                    series_choice_ = k;
                    post(":plot " + names[k]);
                }
            ImGui::EndCombo();
        }
        mark("series");
        const ImVec2 a = ImGui::GetCursorScreenPos();
        const ImVec2 size(ImGui::GetContentRegionAvail().x, std::max(30.0f, ImGui::GetContentRegionAvail().y - 4));
        const ImVec2 b(a.x + size.x, a.y + size.y);
        ImDrawList* dl = ImGui::GetWindowDrawList();
        dl->AddRectFilled(a, b, IM_COL32(255, 255, 255, 255));
        dl->AddRect(a, b, IM_COL32(120, 120, 120, 255));
        const auto& ts = p.series_t;
        const auto& vs = p.series_v;
        if (ts.size() >= 2) {
            double lo = INFINITY, hi = -INFINITY;
            for (double v : vs)
                if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
            if (!(hi > lo)) hi = lo + 1;
            const double tlo = ts.front(), thi = std::max(ts.back(), p.t);
            auto X = [&](double t) { return a.x + 2 + static_cast<float>((t - tlo) / std::max(thi - tlo, 1e-12)) * (size.x - 4); };
            auto Y = [&](double v) { return b.y - 2 - static_cast<float>((v - lo) / (hi - lo)) * (size.y - 4); };
            std::vector<ImVec2> pts;
            const std::size_t stride = std::max<std::size_t>(1, ts.size() / static_cast<std::size_t>(2 * size.x));
            for (std::size_t k = 0; k < ts.size(); k += stride)
                if (std::isfinite(vs[k])) pts.emplace_back(X(ts[k]), Y(vs[k]));
            dl->PushClipRect(a, b, true);
            if (pts.size() >= 2) dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(20, 60, 160, 255), 0, 1.5f);
            dl->AddLine(ImVec2(X(p.t), a.y), ImVec2(X(p.t), b.y), IM_COL32(200, 30, 30, 255));
            char buf[64];
            std::snprintf(buf, sizeof buf, "%.4g", hi);
            dl->AddText(ImVec2(a.x + 3, a.y + 1), IM_COL32(90, 90, 90, 255), buf);
            std::snprintf(buf, sizeof buf, "%.4g", lo);
            dl->AddText(ImVec2(a.x + 3, b.y - ImGui::GetTextLineHeight() - 1), IM_COL32(90, 90, 90, 255), buf);
            std::snprintf(buf, sizeof buf, "t %.3g .. %.3g", tlo, thi);
            dl->AddText(ImVec2(b.x - ImGui::CalcTextSize(buf).x - 3, b.y - ImGui::GetTextLineHeight() - 1),
                        IM_COL32(90, 90, 90, 255), buf);
            dl->PopClipRect();
        } else {
            dl->AddText(ImVec2(a.x + 4, a.y + 4), IM_COL32(90, 90, 90, 255), "no rows yet");
        }
        ImGui::Dummy(size);
    }
    markPanel("Plot");
    ImGui::End();
}

float Panels::viewPanel(const Published& p, float x, float y, float w, float max_h) {
    if (begin("View", x, y, w, 138, max_h)) {
        int k = 0;
        for (render::View view : render::kAllViews) {
            const std::string v(render::viewName(view));
            if (k++ % 3) ImGui::SameLine(10 + 105.0f * ((k - 1) % 3));
            if (ImGui::RadioButton(v.c_str(), p.view == v) && p.view != v) post(std::string("view ") + v);
            mark((std::string("view_") + v).c_str());
        }
        if (ImGui::Button("zoom off")) post("zoom off");
        mark("zoom_off");
        ImGui::SameLine();
        ImGui::TextDisabled("%s", p.has_zoom ? fmt::format("[{:.3g}, {:.3g}] x [{:.3g}, {:.3g}]", p.zoom[0], p.zoom[2],
                                                           p.zoom[1], p.zoom[3]).c_str()
                                              : "whole packing");
        ImGui::TextDisabled("click: inspect  right-drag: zoom");
        ImGui::TextDisabled("drag: pan  wheel: zoom about the pointer");
    }
    return end("View");
}

float Panels::inspector(const Published& p, float x, float y, float w, float max_h) {
    if (begin("Inspector", x, y, w, 150, max_h)) {
        ImGui::SetNextItemWidth(80);
        const bool enter = ImGui::InputText("##grain", grain_, sizeof grain_,
                                            ImGuiInputTextFlags_CharsDecimal | ImGuiInputTextFlags_EnterReturnsTrue);
        mark("grain_input");
        ImGui::SameLine();
        if (ImGui::Button("grain") || enter) post(std::string("grain ") + grain_);
        mark("grain_go");
        ImGui::SameLine();
        ImGui::TextDisabled("or click a disk");
        // The disk's fields one to a line (grain's one long line does not fit the column), each
        // line within the panel's width.
        ImGui::BeginGroup();
        const json& d = p.inspected_data;
        if (!p.inspected || !d.contains("id")) {
            ImGui::TextWrapped("%s", p.inspector.empty() ? "(nothing picked)" : p.inspector.c_str());
        } else {
            const std::string head = p.inspector.substr(0, p.inspector.find('\n'));
            ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.1f, 0.2f, 0.6f, 1));
            ImGui::TextWrapped("%s", head.c_str());
            ImGui::PopStyleColor();
            auto num = [&](const char* k) { return d.value(k, NAN); };
            ImGui::Text("x = (%.6f, %.6f)", num("x"), num("y"));
            ImGui::Text("r = %.5g   mass = %.4g", num("r"), num("mass"));
            ImGui::Text("v = (%+.4e, %+.4e)", num("vx"), num("vy"));
            ImGui::Text("omega = %+.4e   theta = %.4f", num("omega"), num("theta"));
            ImGui::Text("ke = %.4e", num("ke"));
            ImGui::Text("force = (%+.4e, %+.4e)", num("fx"), num("fy"));
            const json contacts = d.value("contacts", json::array());
            ImGui::Text("%zu contacts (S sliding, C closed)", contacts.size());
            for (const json& c : contacts)
                ImGui::Text("  %6lld %s  fn = %.5g  ft = %+.5g", c.value("other", -1LL),
                            c.value("status", std::string("?")).c_str(), c.value("fn", NAN), c.value("ft", NAN));
        }
        ImGui::EndGroup();
        mark("inspector_text");
    }
    return end("Inspector");
}

float Panels::parameters(const Published& p, float x, float y, float w, float h) {
    if (beginPanel("Parameters (set)", x, y, w, h)) {
        ImGui::SetNextItemWidth(w - 120);
        ImGui::InputText("##param_value", param_value_, sizeof param_value_);
        mark("param_input");
        ImGui::SameLine();
        if (ImGui::Button("set") && !param_key_.empty()) post(fmt::format("set {} {}", param_key_, param_value_));
        mark("param_set");
        ImGui::SameLine();
        ImGui::TextDisabled("%s", param_key_.empty() ? "pick a key" : "");
        ImGui::BeginChild("##params", ImVec2(0, 0), true);
        for (const auto& [key, value] : p.params.items()) {
            const std::string label = fmt::format("{} = {}", key, value.get<std::string>());
            if (ImGui::Selectable(label.c_str(), key == param_key_)) {
                param_key_ = key;
                std::snprintf(param_value_, sizeof param_value_, "%s", value.get<std::string>().c_str());
            }
        }
        ImGui::EndChild();
    }
    const float bottom = ImGui::GetWindowPos().y + ImGui::GetWindowSize().y;
    markPanel("Parameters");
    ImGui::End();
    return bottom;
}

void Panels::sessionPanel(const Published& p, float x, float y, float w, float h) {
    if (beginPanel("Session", x, y, w, h)) {
        if (ImGui::Button("snap")) post(fmt::format("snap {}/workbench-{:03d}.png", out_, ++snap_count_));
        mark("snap");
        ImGui::SameLine();
        if (ImGui::Button(recording_ ? "record stop" : "record")) {
            post(recording_ ? std::string("record stop") : fmt::format("record {}/workbench-{:03d}.mp4", out_, ++movie_count_));
            recording_ = !recording_;
        }
        mark("record");
        ImGui::SameLine();
        if (ImGui::Button("save run")) post(fmt::format("save {}/workbench-{:03d}.h5 --force", out_, ++save_count_));
        mark("save_run");
        ImGui::SameLine();
        if (ImGui::Button("save script")) post(fmt::format(":save-script {}/workbench-session.txt", out_));
        mark("save_script");
        ImGui::SetNextItemWidth(w - 16);
        if (ImGui::InputTextWithHint("##command", "a console command, Enter", command_, sizeof command_,
                                     ImGuiInputTextFlags_EnterReturnsTrue)) {
            if (command_[0]) post(command_);
            command_[0] = '\0';
            ImGui::SetKeyboardFocusHere(-1);
        }
        mark("command_input");
        ImGui::BeginChild("##log", ImVec2(0, 0), true);
        for (const LogEntry& e : p.log) {
            ImGui::TextColored(ImVec4(0.1f, 0.2f, 0.6f, 1), "> %s", e.line.c_str());
            if (!e.ok) ImGui::TextColored(ImVec4(0.7f, 0.1f, 0.1f, 1), "%s", e.text.c_str());
            else if (!e.text.empty()) ImGui::TextWrapped("%s", e.text.substr(0, 300).c_str());
        }
        ImGui::SetScrollHereY(1.0f);
        ImGui::EndChild();
    }
    markPanel("Session");
    ImGui::End();
}

// The mouse on the scene, outside every panel.
void Panels::scene(const Published& p, const render::Mapping& m, const render::Mapping& full, int width, int height) {
    ImGuiIO& io = ImGui::GetIO();
    if (!io.WantTextInput && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) {
        bool playing;
        {
            std::lock_guard lock(hub_.m);
            playing = hub_.playing;
        }
        post(playing ? ":pause" : ":play");
    }
    if (!p.frame) return;
    if (p.inspected) { // a ring around the inspected disk (where it was when inspected)
        const float cx = static_cast<float>(m.px(p.inspected_xyr[0])), cy = static_cast<float>(m.py(p.inspected_xyr[1]));
        const float r = static_cast<float>(p.inspected_xyr[2] * m.scale);
        ImGui::GetBackgroundDrawList()->AddCircle(ImVec2(cx, cy), r + 2, IM_COL32(230, 20, 120, 255), 48, 2.5f);
    }
    const bool over_panel = io.WantCaptureMouse;
    const ImVec2 mp = io.MousePos;
    // Start a gesture on the scene.
    if (!dragging_ && !over_panel) {
        for (int b = 0; b < 2; ++b)
            if (ImGui::IsMouseClicked(b)) {
                dragging_ = true;
                drag_button_ = b;
                drag_x0_ = mp.x;
                drag_y0_ = mp.y;
            }
        if (io.MouseWheel != 0 && mp.x >= 0) {
            // Zoom about the pointer: the world point under it stays there.
            const double f = std::pow(0.8, io.MouseWheel);
            const ImVec2 c = toWorld(m, mp.x, mp.y);
            const ImVec2 a = toWorld(m, area_x0_, static_cast<float>(height)), b = toWorld(m, area_x1_, 0);
            post(zoomLine(c.x + (a.x - c.x) * f, c.y + (a.y - c.y) * f, c.x + (b.x - c.x) * f, c.y + (b.y - c.y) * f));
        }
    }
    if (!dragging_) return;
    const float dx = mp.x - drag_x0_, dy = mp.y - drag_y0_;
    const bool moved = std::abs(dx) > 4 || std::abs(dy) > 4;
    ImDrawList* fg = ImGui::GetForegroundDrawList();
    if (drag_button_ == 1 && moved)
        fg->AddRect(ImVec2(std::min(drag_x0_, mp.x), std::min(drag_y0_, mp.y)),
                    ImVec2(std::max(drag_x0_, mp.x), std::max(drag_y0_, mp.y)), IM_COL32(20, 60, 200, 255), 0, 0, 2);
    if (drag_button_ == 0 && moved)
        fg->AddLine(ImVec2(drag_x0_, drag_y0_), mp, IM_COL32(20, 60, 200, 255), 2);
    if (!ImGui::IsMouseReleased(drag_button_)) return;
    dragging_ = false;
    if (drag_button_ == 0 && !moved) {
        const ImVec2 w = toWorld(m, drag_x0_, drag_y0_);
        post(fmt::format("pick {:.6g} {:.6g}", w.x, w.y));
    } else if (drag_button_ == 1 && moved) {
        const ImVec2 a = toWorld(m, std::min(drag_x0_, mp.x), std::max(drag_y0_, mp.y));
        const ImVec2 b = toWorld(m, std::max(drag_x0_, mp.x), std::min(drag_y0_, mp.y));
        post(zoomLine(a.x, a.y, b.x, b.y));
    } else if (drag_button_ == 0 && moved) {
        // Pan: the visible rectangle moves against the drag.
        const ImVec2 a = toWorld(m, area_x0_ - dx, static_cast<float>(height) - dy),
                     b = toWorld(m, area_x1_ - dx, -dy);
        post(zoomLine(a.x, a.y, b.x, b.y));
    }
    (void)full;
    (void)width;
}

} // namespace gs::workbench
