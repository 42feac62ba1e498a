// The views a frame can be drawn as, their names on the command line, and what each needs
// copied out of the engine.
#pragma once

#include "frame.h"

#include <array>
#include <string>
#include <string_view>

namespace gs::render {

enum class View { Ke, KeHot, Velocity, Sliding, Boxes, Forces, Status, Rotation, Displacement };

constexpr std::array<View, 9> kAllViews = {View::Ke,     View::KeHot,  View::Velocity,
                                           View::Sliding, View::Boxes,  View::Forces,
                                           View::Status,  View::Rotation, View::Displacement};

// "ke", "ke-hot", "velocity", "sliding", "boxes", "forces", "status", "rotation", "displacement".
std::string_view viewName(View v);
// Throws std::invalid_argument naming the value and listing the allowed names.
View parseView(const std::string& name);
// "ke, ke-hot, velocity, ..." for help texts.
std::string viewNames();

FrameNeeds needsOf(View v);
// The union of what several views need.
FrameNeeds& operator|=(FrameNeeds& a, const FrameNeeds& b);

} // namespace gs::render
