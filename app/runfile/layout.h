// The names of the run file (docs/run-file.md): every group, dataset and attribute that
// grainscope writes or reads, spelled once. This header is the source of truth for the
// layout; the code of app/runfile uses these names and nothing outside app/runfile names
// an HDF5 object (the commands, film, the console and the studies go through run_reader.h
// and the writers of app/runfile).
//
// Paths are relative to the file's root (no leading '/'), as the h5:: layer takes them;
// join() builds the longer ones ("events/failure").
#pragma once

#include <string>

namespace gs::layout {

inline std::string join(const std::string& a, const std::string& b) { return a + "/" + b; }

// ---- Root ----------------------------------------------------------------------------
inline constexpr const char* kScene = "scene";           // dataset: the resolved scene (TOML text)
inline constexpr const char* kSeries = "series";         // group: one dataset a column
inline constexpr const char* kSnapshots = "snapshots";   // group: one group a snapshot
inline constexpr const char* kEvents = "events";         // group: one group an event
inline constexpr const char* kCheckpoint = "checkpoint"; // group: the two slots
inline constexpr const char* kEventStates = "event_states"; // group: one group an event (below)

// Root attributes.
inline constexpr const char* kVersion = "grainscope_version";
inline constexpr const char* kGitCommit = "git_commit";
inline constexpr const char* kCreatedUtc = "created_utc";
inline constexpr const char* kWallSeconds = "wall_seconds";
inline constexpr const char* kStepsRun = "steps_run";
inline constexpr const char* kLastStop = "last_stop";
inline constexpr const char* kSceneChecksum = "scene_fnv1a";
inline constexpr const char* kDt = "dt";
inline constexpr const char* kDtSetBy = "dt_set_by";
inline constexpr const char* kSegments = "segments";
// The --until of the segment under way: present while it runs and after it was interrupted or
// killed (resume goes on to it), removed when the segment reaches it or the run its end.
inline constexpr const char* kSegmentUntil = "segment_until";

// ---- /series -------------------------------------------------------------------------
// The column names are engine/observables.h's sampleNames(); these are the ones the
// readers and the recorder name themselves.
namespace series {
inline constexpr const char* kT = "t";
inline constexpr const char* kStep = "step";
inline constexpr const char* kDense = "dense";
inline constexpr const char* kPhase = "phase";
inline constexpr const char* kSliding = "sliding";
inline constexpr const char* kContacts = "contacts";
inline constexpr const char* kFOverF0 = "f_over_f0";
inline constexpr const char* kEkin = "ekin";
inline constexpr const char* kStiffness = "stiffness";
inline constexpr const char* kTtest = "ttest";
inline constexpr const char* kPressure = "pressure"; // added after the first files: may be absent
} // namespace series

// ---- /snapshots/<step> (snapshotName: the step, zero-padded to 10 digits) --------------
namespace snapshot {
inline constexpr std::size_t kNameDigits = 10;
// Attributes.
inline constexpr const char* kT = "t";
inline constexpr const char* kStep = "step";
inline constexpr const char* kFY = "f_y";
inline constexpr const char* kFX = "f_x";
inline constexpr const char* kPhase = "phase";
inline constexpr const char* kStop = "stop"; // attribute: 1 on the snapshot a segment's stop wrote
inline constexpr const char* kDense = "dense";
// Datasets.
inline constexpr const char* kX = "x";
inline constexpr const char* kV = "v";
inline constexpr const char* kTheta = "theta";
inline constexpr const char* kOmega = "omega";
inline constexpr const char* kR = "r";
inline constexpr const char* kWalls = "walls";
inline constexpr const char* kBox = "box"; // periodic scenes only
inline constexpr const char* kContactIj = "contact_ij";
inline constexpr const char* kContactStatus = "contact_status";
inline constexpr const char* kContactFn = "contact_fn";
inline constexpr const char* kContactFt = "contact_ft";
inline constexpr const char* kContactPoint = "contact_point";
inline constexpr const char* kContactNormal = "contact_normal";
// What `grainscope modes` adds.
inline constexpr const char* kModeVector = "mode_vector";                  // dataset N x 3
inline constexpr const char* kModeEigenvalues = "mode_eigenvalues";        // dataset k
inline constexpr const char* kModeRotationScale = "mode_rotation_scale";   // attribute
inline constexpr const char* kModeWallRight = "mode_wall_right";           // attribute
inline constexpr const char* kModeWallTop = "mode_wall_top";               // attribute
} // namespace snapshot

// ---- /events -------------------------------------------------------------------------
namespace event {
// Groups.
inline constexpr const char* kParticleDampingStart = "particle_damping_start";
inline constexpr const char* kLoadingStart = "loading_start";
inline constexpr const char* kFailure = "failure";
inline constexpr const char* kPrecursors = "precursors"; // a table, not an event
inline constexpr const char* kCells = "cells";           // a table: the averaged rule's cells
// Attributes of the events.
inline constexpr const char* kT = "t";
inline constexpr const char* kStep = "step";
inline constexpr const char* kEkin = "ekin";
inline constexpr const char* kEkinWalls = "ekin_walls";
inline constexpr const char* kMeanOverlapRatio = "mean_overlap_ratio";
inline constexpr const char* kLx = "lx";
inline constexpr const char* kLy = "ly";
inline constexpr const char* kContacts = "contacts";
inline constexpr const char* kWallSeconds = "wall_seconds";
inline constexpr const char* kTLoad = "t_load";
inline constexpr const char* kFOverF0 = "f_over_f0";
// Attributes of a precursor table rebuilt by `grainscope events`.
inline constexpr const char* kRebuiltOffline = "rebuilt_offline";
inline constexpr const char* kThreshold = "threshold";
inline constexpr const char* kRecovery = "recovery";
inline constexpr const char* kWindow = "window";
inline constexpr const char* kRule = "rule";
inline constexpr const char* kCell = "cell";
inline constexpr const char* kSignificance = "significance";
inline constexpr const char* kNoiseCells = "noise_cells";
inline constexpr const char* kMinSliding = "min_sliding";
// The columns of /events/precursors: precursorColumns() (recorder.h), from one table.
// Its column names, in column order (`complete`, a bool, last).
namespace precursor {
inline constexpr const char* kTStart = "t_start";
inline constexpr const char* kTMin = "t_min";
inline constexpr const char* kTEnd = "t_end";
inline constexpr const char* kFOverF0 = "f_over_f0";
inline constexpr const char* kSlidingBefore = "sliding_before";
inline constexpr const char* kSlidingMin = "sliding_min";
inline constexpr const char* kSlidingMaxBefore = "sliding_max_before";
inline constexpr const char* kDropFraction = "drop_fraction";
inline constexpr const char* kEkinPeak = "ekin_peak";
inline constexpr const char* kTEkinPeak = "t_ekin_peak";
inline constexpr const char* kStiffnessMin = "stiffness_min";
inline constexpr const char* kTtestMax = "ttest_max";
inline constexpr const char* kNoise = "noise";
inline constexpr const char* kNeed = "need";
inline constexpr const char* kComplete = "complete";
} // namespace precursor
// The catalogue's columns of /events/precursors, after `complete` (each event measured on the
// file's rows and snapshots: docs/analyses.md, "The precursor catalogue"; NaN where the file
// lacks what a quantity needs).
namespace measure {
// Where: at the snapshot nearest the E_kin peak, on the non-affine kinetic energy.
inline constexpr const char* kTSnapshot = "t_snapshot";           // the peak state's (or snapshot's) time
inline constexpr const char* kTRiseFrom = "t_rise_from";          // the onset state's (or snapshot's) time
inline constexpr const char* kXEpicentre = "x_epicentre";
inline constexpr const char* kYEpicentre = "y_epicentre";
inline constexpr const char* kRadius = "radius";                  // of the region it shook
inline constexpr const char* kHotFraction = "hot_fraction";       // the paper's measure (raw E_kin)
inline constexpr const char* kHotShare = "hot_share";
inline constexpr const char* kHotFractionNa = "hot_fraction_na";  // the same on the non-affine E_kin
inline constexpr const char* kHotShareNa = "hot_share_na";
inline constexpr const char* kHotFractionRise = "hot_fraction_rise"; // on the rise over the onset
inline constexpr const char* kHotShareRise = "hot_share_rise";
// How big.
inline constexpr const char* kDrop = "drop";                      // M_s before - M_s min
inline constexpr const char* kDropPerDisk = "drop_per_disk";      // drop / N
inline constexpr const char* kEnergyReleased = "energy_released";
inline constexpr const char* kStressDrop = "stress_drop";
inline constexpr const char* kDuration = "duration";
// What it changed: contacts between the snapshots just before and just after.
inline constexpr const char* kContactsLost = "contacts_lost";
inline constexpr const char* kContactsGained = "contacts_gained";
inline constexpr const char* kLostPermanently = "lost_permanently";
inline constexpr const char* kGainedPermanently = "gained_permanently";
inline constexpr const char* kContactsChange = "contacts_change"; // M at t_min - M at t_start
// Stability.
inline constexpr const char* kKMin = "k_min";                      // the least k over the event's rows
inline constexpr const char* kTStiffnessMin = "t_stiffness_min";
inline constexpr const char* kLeadTime = "lead_time";             // t_ekin_peak - t_stiffness_min
} // namespace measure
// The columns of /events/cells (PrecursorRow, the averaged rule's input): the cell's centre,
// the mean M_s over its steps, f/f0, E_kin and M just after it.
namespace cell {
inline constexpr const char* kT = "t";
inline constexpr const char* kSliding = "sliding";
inline constexpr const char* kFOverF0 = "f_over_f0";
inline constexpr const char* kEkin = "ekin";
inline constexpr const char* kContacts = "contacts";
} // namespace cell
} // namespace event

// ---- /event_states/<row> (row: the event's row of /events/precursors, 6 digits) ----------
// The states the precursor watch caught (engine/event_states.h): two groups laid out as
// snapshots (/snapshots/<step>, without contacts: contact_* have no rows).
namespace event_states {
inline constexpr std::size_t kNameDigits = 6;
inline constexpr const char* kRow = "row";         // attribute: the event's row when written
inline constexpr const char* kTStart = "t_start";  // attribute: the event's t_start (its key)
inline constexpr const char* kTEnd = "t_end";      // attribute
inline constexpr const char* kOnset = "onset";     // group: the entry of the onset cell
inline constexpr const char* kPeak = "peak";       // group: the largest E_kin from onset to end
inline constexpr const char* kEkin = "ekin";       // attribute of onset and peak: E_kin of the disks
} // namespace event_states

// ---- /checkpoint/{a,b} ---------------------------------------------------------------
namespace checkpoint {
inline constexpr const char* kSlotA = "checkpoint/a";
inline constexpr const char* kSlotB = "checkpoint/b";
inline constexpr const char* kOldLayoutX = "checkpoint/x"; // grainscope before two slots
// Per-disk datasets (storage order).
inline constexpr const char* kX = "x";
inline constexpr const char* kY = "y";
inline constexpr const char* kVx = "vx";
inline constexpr const char* kVy = "vy";
inline constexpr const char* kTheta = "theta";
inline constexpr const char* kOmega = "omega";
inline constexpr const char* kFx = "fx";
inline constexpr const char* kFy = "fy";
inline constexpr const char* kTorque = "torque";
inline constexpr const char* kR = "r";
inline constexpr const char* kMass = "mass";
inline constexpr const char* kInertia = "inertia";
inline constexpr const char* kId = "id";
// The Verlet list and its history.
inline constexpr const char* kPairI = "pair_i";
inline constexpr const char* kPairJ = "pair_j";
inline constexpr const char* kPairSpring = "pair_spring";
inline constexpr const char* kPairStatus = "pair_status";
inline constexpr const char* kPairFn = "pair_fn";
inline constexpr const char* kPairFt = "pair_ft";
inline constexpr const char* kXRef = "x_ref";
inline constexpr const char* kYRef = "y_ref";
inline constexpr const char* kRebuilds = "rebuilds";
inline constexpr const char* kListSkin = "list_skin";
inline constexpr const char* kListBuiltStep = "list_built_step";
// Gear's derivatives: dataset and attribute `gear`, dataset `wall_gear`.
inline constexpr const char* kGear = "gear";
inline constexpr const char* kWallGear = "wall_gear";
// Walls and box: `wall_<name>` and `box_<name>` attributes (the names: wall:: and box:: below).
inline constexpr const char* kWallsPresent = "walls_present";
inline constexpr const char* kWallPrefix = "wall_";
inline constexpr const char* kBoxPeriodic = "box_periodic";
inline constexpr const char* kBoxPrefix = "box_";
inline constexpr const char* kBoxLx = "box_lx";
inline constexpr const char* kBoxLy = "box_ly";
// The scalars after those prefixes, in storage order.
namespace wall {
inline constexpr const char* kXLeft = "x_left";
inline constexpr const char* kXRight = "x_right";
inline constexpr const char* kYBottom = "y_bottom";
inline constexpr const char* kYTop = "y_top";
inline constexpr const char* kVRight = "v_right";
inline constexpr const char* kVTop = "v_top";
inline constexpr const char* kFLeft = "f_left";
inline constexpr const char* kFRight = "f_right";
inline constexpr const char* kFBottom = "f_bottom";
inline constexpr const char* kFTop = "f_top";
inline constexpr const char* kFAppliedX = "f_applied_x";
inline constexpr const char* kFAppliedY = "f_applied_y";
} // namespace wall
namespace box {
inline constexpr const char* kXLo = "x_lo";
inline constexpr const char* kYLo = "y_lo";
inline constexpr const char* kLx = "lx";
inline constexpr const char* kLy = "ly";
} // namespace box
// Protocol.
inline constexpr const char* kPhase = "phase";
inline constexpr const char* kTLoadStart = "t_load_start";
inline constexpr const char* kLx0 = "lx0";
inline constexpr const char* kLy0 = "ly0";
inline constexpr const char* kFailed = "failed";
inline constexpr const char* kTFailure = "t_failure";
inline constexpr const char* kFOverF0Failure = "f_over_f0_failure";
inline constexpr const char* kStepFailure = "step_failure";
inline constexpr const char* kDone = "done";
inline constexpr const char* kFireAlpha = "fire_alpha";
inline constexpr const char* kFirePositive = "fire_positive";
inline constexpr const char* kLoadOffset = "load_offset";
// Time, energy, transitions (`total_<cs..oc>`, `sample_<cs..oc>`).
inline constexpr const char* kTime = "time";
inline constexpr const char* kStep = "step";
inline constexpr const char* kWork = "work";
inline constexpr const char* kEnergy0 = "energy0";
inline constexpr const char* kResetEnergy = "reset_energy";
inline constexpr const char* kTotalPrefix = "total_";
inline constexpr const char* kSamplePrefix = "sample_";
// The transitions after those prefixes (engine's kTransitionCount, in its order).
inline constexpr const char* kTransitionNames[] = {"cs", "sc", "so", "co", "os", "oc"};
// What ties it to the rest of the file.
inline constexpr const char* kSeriesRows = "series_rows";
inline constexpr const char* kStepsRun = "steps_run";
inline constexpr const char* kWallSeconds = "wall_seconds";
inline constexpr const char* kSequence = "sequence";
inline constexpr const char* kComplete = "complete";
// The recorder's trigger state (precursor detection on).
inline constexpr const char* kTrigger = "trigger";
inline constexpr const char* kDetector = "detector";
inline constexpr const char* kEventStates = "event_states"; // dataset: PrecursorWatch::saveStates
inline constexpr const char* kHeldRows = "held_rows";
inline constexpr const char* kHeldRowsExtra = "held_rows_extra";
inline constexpr const char* kWrittenTotals = "written_totals";
inline constexpr const char* kHeldSnapshots = "held_snapshots";
inline constexpr const char* kKeepFrom = "keep_from";
inline constexpr const char* kKeepUntil = "keep_until";
inline constexpr const char* kLastWrittenT = "last_written_t";
inline constexpr const char* kPrecursorRows = "precursor_rows";
inline constexpr const char* kCellRows = "cell_rows";
} // namespace checkpoint

} // namespace gs::layout
