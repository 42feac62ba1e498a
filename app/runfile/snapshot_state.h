// A Simulation rebuilt from a snapshot of a run file, for the analyses that need the state
// of one moment (`grainscope modes`). A snapshot holds positions, velocities, spins and the
// contacts with their forces and statuses, not the tangential springs: each spring is
// recovered from its force, Ft = -kt D_t - gamma_t (dD_t/dt), so forces and statuses are the
// recorded ones. The movable walls' velocities are not recorded and are taken as 0.
#pragma once

#include "scene/scene_params.h"
#include "snapshot.h"
#include "engine/simulation.h"

namespace gs {

Simulation simulationFromSnapshot(const SnapshotData& d, const SceneParams& scene, hid_t file);

} // namespace gs
