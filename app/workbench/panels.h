// The workbench's Dear ImGui panels, built on the render thread inside the HUD's ImGui frame
// (render/ui.h). They read a Published state and post command lines to the Hub; they never touch
// the session. Mouse on the scene (outside every panel): a click picks a disk (`pick X Y`), a
// right-button drag zooms to its rectangle, a left drag pans, the wheel zooms about the pointer
// (each a `zoom x0 y0 x1 y1`); Space plays or pauses.
#pragma once

#include "hub.h"
#include "render/renderer.h"

#include <map>
#include <string>
#include <utility>

namespace gs::workbench {

// The columns the panels take at the left and at the right of a frame `width` pixels wide: the
// packing is laid out between them (render::RenderSettings::inset_left, inset_right), so that
// no panel covers the box. 0 where the frame is too narrow (under 1032 px) to leave the packing
// 320 px between them; the panels then cover its sides.
int panelInset(int width);

class Panels {
public:
    Panels(Hub& hub, std::string out_dir) : hub_(hub), out_(std::move(out_dir)) {}
    // Called once per ImGui frame. `m`: the world -> pixel mapping of the frame drawn;
    // `full`: that of the whole packing (no zoom), for zooming out and panning.
    void build(const Published& p, const render::Mapping& m, const render::Mapping& full, int width, int height,
               std::uint64_t tag);
    // A panel's text changed its height in the last build: the next frame lays the panels out
    // again (the render loop draws it at once). Cleared by the call.
    bool takeRelayout() { return std::exchange(relayout_, false); }

private:
    void post(const std::string& line);
    void mark(const char* name);
    // A panel at (x, y), w wide: as high as its content was in the last frame (`fallback` before
    // the first), at most max_h. end() records its rectangle ("panel_NAME" in the widgets) and
    // its content's height, and gives its bottom edge.
    bool begin(const char* name, float x, float y, float w, float fallback, float max_h);
    float end(const char* name);
    void markPanel(const char* name); // the current window's rectangle as "panel_NAME"
    // The panels, each given its top edge; the sized ones return their bottom edge.
    float transport(const Published& p, float x, float y, float w, float max_h);
    float timeline(const Published& p, float x, float y, float w, float max_h);
    void plots(const Published& p, float x, float y, float w, float h);
    float viewPanel(const Published& p, float x, float y, float w, float max_h);
    float inspector(const Published& p, float x, float y, float w, float max_h);
    float parameters(const Published& p, float x, float y, float w, float h);
    void sessionPanel(const Published& p, float x, float y, float w, float h);
    void scene(const Published& p, const render::Mapping& m, const render::Mapping& full, int width, int height);

    Hub& hub_;
    std::string out_;
    std::uint64_t tag_ = 0;
    nlohmann::json widgets_ = nlohmann::json::object();
    char steps_[16] = "100";
    char until_[128] = "f_over_f0 >= 1.5";
    char grain_[16] = "0";
    char command_[256] = "";
    float timeline_t_ = -1; // the slider's value while it is dragged
    std::map<std::string, std::string> param_edit_; // key -> text being edited
    std::string param_key_;
    char param_value_[64] = "";
    int series_choice_ = -1;
    bool dragging_ = false;
    int drag_button_ = -1;
    float drag_x0_ = 0, drag_y0_ = 0;
    int snap_count_ = 0, movie_count_ = 0, save_count_ = 0;
    bool recording_ = false;
    std::map<std::string, float> content_h_; // each sized panel's content height, last frame
    bool relayout_ = false;
    float area_x0_ = 0, area_x1_ = 0;        // the packing's columns (between the insets)
};

} // namespace gs::workbench
