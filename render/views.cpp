// The registry of views (views/list.h) and what reads it.
#include "views.h"

#include <cassert>
#include <stdexcept>

namespace gs::render {

#define GS_VIEW(id) extern const ViewDescriptor kView##id;
#include "views/list.h"
#undef GS_VIEW

namespace {
constexpr const ViewDescriptor* kRegistry[] = {
#define GS_VIEW(id) &kView##id,
#include "views/list.h"
#undef GS_VIEW
};
static_assert(std::size(kRegistry) == kAllViews.size());
} // namespace

const ViewDescriptor& describe(View v) {
    const auto k = static_cast<std::size_t>(v);
    assert(k < std::size(kRegistry) && kRegistry[k]->id == v);
    return *kRegistry[k];
}

std::string_view viewName(View v) { return describe(v).name; }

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

FrameNeeds needsOf(View v) { return describe(v).needs; }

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
