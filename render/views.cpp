#include "views.h"

#include <stdexcept>

namespace gs::render {

std::string_view viewName(View v) {
    switch (v) {
    case View::Ke: return "ke";
    case View::KeHot: return "ke-hot";
    case View::Velocity: return "velocity";
    case View::Sliding: return "sliding";
    case View::Boxes: return "boxes";
    case View::Forces: return "forces";
    case View::Status: return "status";
    case View::Rotation: return "rotation";
    case View::Displacement: return "displacement";
    }
    return "?";
}

std::string viewNames() {
    std::string s;
    for (View v : kAllViews) {
        if (!s.empty()) s += ", ";
        s += viewName(v);
    }
    return s;
}

View parseView(const std::string& name) {
    for (View v : kAllViews)
        if (name == viewName(v)) return v;
    throw std::invalid_argument("unknown view '" + name + "': expected one of " + viewNames());
}

FrameNeeds needsOf(View v) {
    FrameNeeds n; // disks always
    switch (v) {
    case View::Ke:
    case View::KeHot: n.kinetic = true; break;
    case View::Velocity: n.velocity = true; break;
    case View::Sliding:
    case View::Forces: n.contacts = true; break;
    case View::Status: n.contacts = n.changed = true; break;
    case View::Boxes: n.boxes = true; break;
    case View::Rotation: n.rotation = true; break;
    case View::Displacement: n.displacement = true; break;
    }
    return n;
}

FrameNeeds& operator|=(FrameNeeds& a, const FrameNeeds& b) {
    a.disks |= b.disks;
    a.kinetic |= b.kinetic;
    a.velocity |= b.velocity;
    a.contacts |= b.contacts;
    a.changed |= b.changed;
    a.boxes |= b.boxes;
    a.rotation |= b.rotation;
    a.displacement |= b.displacement;
    return a;
}

} // namespace gs::render
