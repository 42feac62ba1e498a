// Interactive panels on top of a frame: the input events of a user (mouse, keys, text) and the
// Dear ImGui calls that build the panels, handed to Renderer::draw. The HUD's ImGui context runs
// them (hud.cpp): one ImGui integration for the HUD, the legend and the panels. No ImGui header
// is needed to fill a UiLayer; `build` itself calls ImGui (it runs with the HUD's context current,
// under the process-wide ImGui mutex, on the renderer's thread).
#pragma once

#include <functional>
#include <vector>

namespace gs::render {

// Keys the panels understand, as indices into ImGui's KeysDown[] (ImGui 1.86's KeyMap).
enum UiKey : int {
    kKeyNone = 0,
    kKeyTab,
    kKeyLeft,
    kKeyRight,
    kKeyUp,
    kKeyDown,
    kKeyPageUp,
    kKeyPageDown,
    kKeyHome,
    kKeyEnd,
    kKeyInsert,
    kKeyDelete,
    kKeyBackspace,
    kKeySpace,
    kKeyEnter,
    kKeyEscape,
    kKeyA,
    kKeyC,
    kKeyV,
    kKeyX,
    kKeyY,
    kKeyZ,
    kKeyCount
};

struct UiEvent {
    enum class Kind { Move, Leave, Down, Up, Wheel, Key, Char };
    Kind kind = Kind::Move;
    float x = 0, y = 0;     // Move: pixel of the frame (top-down)
    int button = 0;         // Down/Up: 0 left, 1 right, 2 middle
    float wheel = 0;        // Wheel: + up (away from the user), in notches
    int key = kKeyNone;     // Key: a UiKey
    bool down = false;      // Key: pressed or released
    unsigned ch = 0;        // Char: a Unicode code point typed
    bool ctrl = false, shift = false, alt = false; // modifiers (Down, Up, Key, Wheel)
};

struct UiLayer {
    // Consumed in order. A button or key that changes state twice in one batch (a click) gets
    // one ImGui frame per change, and a move after a press or release a frame of its own (the
    // frames between are built, not drawn), so no click is lost and a drag starts where it began.
    std::vector<UiEvent> events;
    std::function<void()> build; // the panels: ImGui::Begin ... End; called once per ImGui frame
    float dt = 1.0f / 30.0f;     // seconds since the last frame (ImGui's double-click and repeat timing)
};

} // namespace gs::render
