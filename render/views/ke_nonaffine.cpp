// ke-nonaffine: the ke view of each disk's velocity less the box's affine velocity field at its
// centre (Frame::ke_nonaffine, computed by the app: app/film/frames.h, nonAffineKineticEnergy).
// While the box only deforms, ke is largest near the moving walls (the affine motion); this view
// leaves that out and shows what moves against the box's deformation.
#include "ke.h"

#include "scene_builder.h"

#include <string>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    const Frame& f = b.f;
    keLikeView(b, f.ke_nonaffine, "non-affine kinetic energy per disk, log10");
    Legend& lg = b.s.legend;
    if (f.affine_source.empty()) {
        lg.notes.push_back("no wall velocity known: nothing taken off (= ke)");
    } else {
        lg.notes.push_back("v less the box's affine field (" + f.affine_source + ")");
        if (f.ekin > 0) lg.notes.push_back("sum = " + num(100 * f.ekin_nonaffine / f.ekin, "%.3g") + " % of E_kin");
    }
}
} // namespace

extern constinit const ViewDescriptor kViewKeNonaffine = {
    .id = View::KeNonaffine,
    .name = "ke-nonaffine",
    .help = "like ke, of each disk's velocity less the box's affine velocity field at its centre",
    .needs = {.nonaffine_kinetic = true},
    .build = build,
};

} // namespace gs::render
