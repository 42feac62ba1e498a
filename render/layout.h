// Where the HUD panel, the legend and the packing go in an image, GL-free. The overlays never
// cover a disk or a wall: they sit in columns beside the picture, and the packing is fitted
// into what they leave. Their text scales with the image (UiMetrics). hud.cpp draws exactly
// the lines and heights measured here (hudLines, hudHeight, legendHeight), so the layout is
// known before anything is drawn and the world -> pixel mapping (mapping.h) can use it.
#pragma once

#include "frame.h"
#include "legend.h"

#include <string>
#include <vector>

namespace gs::render {

struct RenderSettings;

// The overlays' text at an image size: ImGui's default font (ProggyClean, monospaced, 7 px
// advance at 13 px) at 13 u pixels, every spacing times u, u = max(1, min(W, H) / 720): the
// pixel font at 1280x720 and below, 1.5x at 1920x1080, 11.4x at 8192x8192.
struct UiMetrics {
    float u = 1;
    float font = 13;    // font size [px]
    float advance = 7;  // every glyph's advance [px]
    float line = 16;    // a text line and the spacing under it
    float pad_x = 6, pad_y = 5; // inside an overlay's border
    float margin = 8;   // between an overlay and the image's edge or the picture
    float bar = 12;     // the legend's colour bar
};
UiMetrics uiMetrics(int width, int height);

// The lines `text` takes when wrapped at `width` pixels as ImGui's TextWrapped does (greedy, at
// spaces; a word longer than the line is broken), with the monospaced advance.
int wrappedLines(const std::string& text, float width, const UiMetrics& ui);

// The HUD panel's text: the title, the view, and the moment's numbers, one short line each,
// then the frame's notes. `view`: the view's name as the HUD shows it.
std::vector<std::string> hudLines(const Frame& f, const std::string& view);
// The height of the two small plots (M_s and log10 E_kin over 6 decades, against f/f0) in a panel of this width.
float hudPlotHeight(float width, const UiMetrics& ui);
// The panel's height at this width: its lines wrapped, the separator before the notes, the
// two plots with their labels, the padding. `plots`: false where they are left out.
float hudHeight(const Frame& f, const std::string& view, float width, const UiMetrics& ui, bool plots = true);
// The legend's height at this width (title, bar and tick labels, swatches, notes).
float legendHeight(const Legend& L, float width, const UiMetrics& ui);

enum class Arrangement {
    Bare,    // no overlay (both off, or no room for them: see frameLayout)
    Columns, // the HUD in a column at the left, the legend in one at the right
    Column,  // both in one column at the left, the legend under the HUD (square and tall images)
    Inset,   // RenderSettings::inset_left/right given (the workbench): the panels' own columns
};
const char* arrangementName(Arrangement a);

struct FrameLayout {
    Arrangement arrangement = Arrangement::Bare;
    UiMetrics ui;
    PixelRect picture;     // the packing (or the zoom rectangle) is fitted and centred in here
    PixelRect hud, legend; // empty when off; legend: the most it may take (fitLegend)
    // The HUD's plots: their height [px]; 0: left out (no room); < 0: they share what the
    // panel's text leaves (Arrangement::Inset).
    float hud_plot = 0;
    // Why the overlays were left out where they were asked for ("" when they were not).
    std::string dropped;
};

// The layout of a frame at the settings' size: among Columns and Column, the one that leaves
// the packing the larger scale (Columns where equal); the HUD as high as hudHeight. Where the
// better leaves the packing less than 35 % of the scale it has alone (images smaller than about
// 400 px), the overlays are left out (Bare, with `dropped` saying so). The view's name, which
// the HUD shows, is taken as the longest there is, so the layout is the same for every view.
FrameLayout frameLayout(const Frame& f, const RenderSettings& s);

// The legend's region fitted to its content: the layout's legend rectangle cut to
// legendHeight (plus a quarter line to spare), never taller than the layout gives.
PixelRect fitLegend(const Legend& L, const FrameLayout& layout);

} // namespace gs::render
