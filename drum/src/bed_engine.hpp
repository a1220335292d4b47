#pragma once
// Bed files and the engine (private to drum/src; the files themselves: bed_io.hpp): a checked bed put into the
// production engine a drum run starts from, and the engine's balls back as a bed.
#include <cstddef>
#include <filesystem>
#include <string>

#include "millsound/drum/bed_io.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// The production engine of `scene` (drum::engine_config, events off) holding the bed, after check_bed: a
/// native bed restores the saved engine state (and its clock) — refused with a clear error when it was
/// written under another time step, ball size or contact-law variant; any other bed inserts its balls with
/// their velocities (ids in file order), the clock at 0, no tangential springs (they form anew).
kernels::Engine engine_from_bed(const Bed& bed, const Scene& scene);

/// A drum run's start from drum.initial_state: the bed read, checked and put into the production engine.
struct InitialState {
  kernels::Engine engine;
  BedFormat format;
  std::size_t balls = 0;
  bool has_velocities = false, has_angular_velocities = false;
  double time_s = 0.0;  ///< the engine clock the run starts at (native beds continue theirs)
  BedFit fit;
};

/// check_bed → engine_from_bed (a native bed: engine first, then the check of its balls); throws SceneError.
InitialState start_from_bed(const Bed& bed, const Scene& scene);

/// start_from_bed(read_bed(scene.drum.initial_state), scene): before anything runs or is written.
InitialState load_initial_state(const Scene& scene);

/// The engine's balls as a bed (ascending id). with_engine_state: also the whole engine state (native bed).
Bed bed_from_engine(const kernels::Engine& engine, bool with_engine_state);

/// The bed files a run writes for output.beds at a stage ("settled", "final"): <stage>.data and/or
/// <stage>.msbed in dir, as output.beds asks (nothing for "none").
void write_run_beds(const std::filesystem::path& dir, const std::string& stage, const kernels::Engine& engine, const Scene& scene);

}  // namespace millsound::drum
