#pragma once
// The persistent thread team that runs the step sweep (pair_sweep.hpp, particle_pass.hpp) for a stretch of
// steps inside one TBB region, and run_steps, the step(n) of every variant (instantiated in variant_*.cpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine_state.hpp"
#include "integrator.hpp"
#include "pair_sweep.hpp"
#include "particle_pass.hpp"
#include "variant.hpp"

namespace millsound::kernels {

/// One stretch of steps run by a team of threads inside a single TBB region (a persistent team). A step is a
/// fixed sequence of phases: the pair pass's colour phases (one item per slab, or one item for all slabs when
/// the grid is not coloured) and the particle pass (one item per particle block). Each phase's items are cut
/// into one contiguous chunk per thread, the cuts at the same place in the drum for every phase (equal pair
/// work on each side), so a thread keeps working on the particles whose cache lines it already holds: with
/// items handed out first-come (tried first) the particle pass ran 2x slower per particle on two threads than
/// on one, every block's lines sitting in the other core's cache. A thread runs its own chunk from the front,
/// then takes what is left of the others' from the back. The thread that completes a phase's last item runs
/// the serial part (after the particle phase: the step's sums and guards, the next step's start, the rebuild
/// test) and opens the next phase. Claims are CAS on (phase tag, front, back), so a stale claim can never
/// take an item of another phase, and waiting is a spin on the open phase, never on a particular thread: the
/// stretch completes with any number of participating threads (TBB guarantees none). Which thread runs an
/// item never changes a result: items of a phase write disjoint particles (colouring) and their sums are
/// added in fixed order afterwards. One region per stretch (a stretch ends at a rebuild, at the last step or
/// on an error) replaces four per step: at ~100 us per step the region entries cost as much as the work.
struct StepTeam {
  static constexpr std::uint32_t kStop = 0xFFFFFFFFu;
  static constexpr int kMaxThreads = 64;
  static constexpr std::uint32_t kMaxPhases = 0xFFF0u;  // phase tags (16 bits) stay unique within a stretch
  struct alignas(64) Range {
    std::atomic<std::uint64_t> v{0};  // tag (16 bits) | front (24) | back (24): items front .. back-1 left
  };
  std::atomic<std::uint32_t> open{0};  // the open phase (kStop: the stretch is over)
  alignas(64) std::atomic<std::uint32_t> done{0};  // items of the open phase completed
  std::atomic<bool> failed{false};
  std::exception_ptr error;  // written once, by the thread that set `failed`
  Range range[kMaxThreads];
  int threads = 1;
  int colour_phases = 1;  // phases per step before the particle phase
  std::uint32_t blocks = 0;  // particle blocks (items of the particle phase; an empty pass has one no-op item)
  std::uint32_t items[4] = {1, 1, 1, 1};  // items per phase within a step
  std::array<std::uint32_t, kMaxThreads + 1> cut[4];  // chunk of thread r in local phase l: cut[l][r] .. cut[l][r+1]
  // written only by the serial part (published by the release store to `open`)
  StepCount k = 0, n = 0;
  bool begun_next = false;  // the stretch stopped with step k begun (rebuild due)
  std::chrono::steady_clock::time_point phase_start;

  int local(std::uint32_t phase) const { return static_cast<int>(phase % static_cast<std::uint32_t>(colour_phases + 1)); }
  static std::uint64_t pack(std::uint32_t phase, std::uint32_t front, std::uint32_t back) {
    return (std::uint64_t{phase & 0xFFFFu} << 48) | (std::uint64_t{front} << 24) | back;
  }
  void open_phase(std::uint32_t phase) {  // serial part only
    if (phase != kStop) {
      const int l = local(phase);
      for (int r = 0; r < threads; ++r) range[r].v.store(pack(phase, cut[l][r], cut[l][r + 1]), std::memory_order_relaxed);
    }
    done.store(0, std::memory_order_relaxed);
    open.store(phase, std::memory_order_release);
  }
  bool claim(int r, std::uint32_t phase, bool from_back, std::uint32_t& item) {
    std::uint64_t cur = range[r].v.load(std::memory_order_acquire);
    for (;;) {
      const std::uint32_t front = static_cast<std::uint32_t>(cur >> 24) & 0xFFFFFFu, back = static_cast<std::uint32_t>(cur) & 0xFFFFFFu;
      if ((cur >> 48) != (phase & 0xFFFFu) || front >= back) return false;
      const std::uint64_t next = from_back ? cur - 1 : cur + (std::uint64_t{1} << 24);
      if (range[r].v.compare_exchange_weak(cur, next, std::memory_order_acq_rel, std::memory_order_acquire)) {
        item = from_back ? back - 1 : front;
        return true;
      }
    }
  }
  void fail() {
    if (!failed.exchange(true)) error = std::current_exception();
  }
};

inline void spin_wait(int& spins) {
  if (++spins < 2048) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  } else {
    std::this_thread::yield();  // the thread we wait for may have been descheduled (a loaded machine)
  }
}

/// Item `item` of phase `phase` of the stretch (items past a phase's real count are no-ops).
template <class V>
void run_team_item(EngineState& s, StepTeam& t, std::uint32_t phase, std::uint32_t item) {
  const int l = t.local(phase);
  if (l < t.colour_phases) {
    if (s.grid.phases == 1) {
      for (int slab : s.phase_slabs[0]) pair_slab<V>(s, slab, s.slab_results[slab]);
    } else if (item < s.phase_slabs[l].size()) {
      const int slab = s.phase_slabs[l][item];
      pair_slab<V>(s, slab, s.slab_results[slab]);
    }
  } else if (item < t.blocks) {
    if (t.k + 1 < t.n) particle_block<V, PassMode::finish_and_start_next>(s, item, s.blocks[item]);
    else particle_block<V, PassMode::finish>(s, item, s.blocks[item]);
  }
}

/// Serial part after the last item of `phase`; returns the phase to open (StepTeam::kStop ends the stretch).
inline std::uint32_t after_team_phase(EngineState& s, StepTeam& t, std::uint32_t phase) {
  using Clock = std::chrono::steady_clock;
  const int l = t.local(phase);
  if (t.failed) return StepTeam::kStop;
  if (l < t.colour_phases - 1) return phase + 1;
  const Clock::time_point now = Clock::now();
  if (l == t.colour_phases - 1) {
    s.times.pairs_s += std::chrono::duration<double>(now - t.phase_start).count();
    t.phase_start = now;
    return phase + 1;
  }
  s.times.particles_s += std::chrono::duration<double>(now - t.phase_start).count();
  try {
    s.started = t.k + 1 < t.n;
    finish_step(s, s.started);
  } catch (...) {
    t.fail();
    return StepTeam::kStop;
  }
  ++s.times.steps;
  s.times.pair_contacts += s.monitors.pair_contacts;
  s.times.wall_contacts += s.monitors.wall_contacts;
  if (++t.k == t.n) return StepTeam::kStop;
  // the next step begins (its opening kick and drift ran in the particle phase)
  s.started = false;
  ++s.step;
  s.time = static_cast<double>(s.step) * s.dt;
  s.cylinder_angle += s.omega * s.dt;
  if (s.displacement_bound_m > 0.5 * s.config.skin_m || phase + 1 + 4 > StepTeam::kMaxPhases) {
    t.begun_next = true;  // rebuild outside the stretch (or a new stretch before the phase tags repeat)
    return StepTeam::kStop;
  }
  t.phase_start = Clock::now();
  return phase + 1;
}

/// What every thread of the team runs.
template <class V>
void team_worker(EngineState& s, StepTeam& t) {
  const int index = tbb::this_task_arena::current_thread_index();
  const int slot = index >= 0 ? index % t.threads : 0;  // stable per thread: the same chunk every step
  std::uint32_t phase = 0;
  for (;;) {
    std::uint32_t open = t.open.load(std::memory_order_acquire);
    int spins = 0;
    while (open < phase) {
      spin_wait(spins);
      open = t.open.load(std::memory_order_acquire);
    }
    if (open == StepTeam::kStop) return;
    phase = open;
    const std::uint32_t total = t.items[t.local(phase)];
    for (int q = 0; q < t.threads; ++q) {
      const int r = (slot + q) % t.threads;
      std::uint32_t item;
      while (t.claim(r, phase, q != 0, item)) {
        try {
          run_team_item<V>(s, t, phase, item);
        } catch (...) {
          t.fail();
        }
        if (t.done.fetch_add(1, std::memory_order_acq_rel) + 1 == total) t.open_phase(after_team_phase(s, t, phase));
      }
    }
    ++phase;
  }
}

/// Cuts every phase of the stretch into one contiguous chunk per thread at the same slabs: cumulative work
/// (list entries + particles) of the slabs split evenly.
inline void cut_team_chunks(const EngineState& s, StepTeam& t, std::size_t blocks) {
  const int P = t.threads;
  const int slabs = s.grid.n[s.grid.slab_axis];
  const PairIndex* rs = s.nl.row_start.data();
  auto work = [&](int slab) {
    const ParticleIndex b = s.grid.slab_start[slab], e = s.grid.slab_start[slab + 1];
    return static_cast<double>(rs[e] - rs[b]) + static_cast<double>(e - b);
  };
  double total = 0.0;
  for (int c = 0; c < slabs; ++c) total += work(c);
  std::array<int, StepTeam::kMaxThreads + 1> slab_cut{};  // thread r: slabs slab_cut[r] .. slab_cut[r+1]-1
  slab_cut[0] = 0;
  double sum = 0.0;
  int c = 0;
  for (int r = 1; r < P; ++r) {
    const double target = total * r / P;
    while (c < slabs && sum + 0.5 * work(c) < target) sum += work(c++);
    slab_cut[r] = c;
  }
  slab_cut[P] = slabs;
  for (int l = 0; l <= t.colour_phases; ++l) {
    auto& cut = t.cut[l];
    cut[0] = 0;
    for (int r = 1; r <= P; ++r) {
      if (l == t.colour_phases) {  // particle blocks: the block holding the first particle of the cut slab
        const std::size_t first = s.grid.slab_start[slab_cut[r]];
        cut[r] = r == P ? t.items[l] : static_cast<std::uint32_t>(std::min<std::size_t>((first + kParticleBlock / 2) / kParticleBlock, blocks));
      } else if (s.grid.phases == 1) {  // one item: all slabs in order
        cut[r] = 1;
      } else {
        const std::vector<int>& list = s.phase_slabs[l];
        cut[r] = r == P ? t.items[l] : static_cast<std::uint32_t>(std::lower_bound(list.begin(), list.end(), slab_cut[r]) - list.begin());
      }
      cut[r] = std::max(cut[r], cut[r - 1]);
    }
    cut[P] = t.items[l];
  }
}

/// Steps k .. n-1 of a step(n) call, step k begun and the list fresh, until a rebuild is due, the last step or
/// an error. Returns the next step; `begun` says whether that step has already begun.
template <class V>
StepCount run_stretch(EngineState& s, StepCount k, StepCount n, bool& begun) {
  StepTeam t;
  t.k = k;
  t.n = n;
  t.colour_phases = s.grid.phases;
  const std::size_t blocks = (s.p.size() + kParticleBlock - 1) / kParticleBlock;
  if (s.blocks.size() < blocks) s.blocks.resize(blocks);
  s.slab_results.resize(static_cast<std::size_t>(s.grid.n[s.grid.slab_axis]));
  for (int l = 0; l < t.colour_phases; ++l)
    t.items[l] = s.grid.phases == 1 ? 1u : static_cast<std::uint32_t>(s.phase_slabs[l].size());
  t.blocks = static_cast<std::uint32_t>(blocks);
  t.items[t.colour_phases] = t.blocks;
  for (std::uint32_t& c : t.items)
    if (c == 0) c = 1;  // an empty phase is one no-op item
  int threads = tbb::this_task_arena::max_concurrency();
  threads = std::min<int>(threads, static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  t.threads = std::clamp(threads, 1, StepTeam::kMaxThreads);
  cut_team_chunks(s, t, blocks);
  t.phase_start = std::chrono::steady_clock::now();
  t.open_phase(0);
  if (t.threads == 1) {
    team_worker<V>(s, t);
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, t.threads, 1),
                      [&](const tbb::blocked_range<int>&) { team_worker<V>(s, t); }, tbb::simple_partitioner());
  }
  if (t.failed) std::rethrow_exception(t.error);
  begun = t.begun_next;
  return t.k;
}

template <class V>
void run_steps(EngineState& s, StepCount n) {
  s.onsets.clear();
  s.ends.clear();
  if (s.needs_setup) {
    rebuild_neighbours(s);
    setup_forces<V>(s);
    s.needs_setup = false;
    s.started = false;
  }
  const double half_skin = 0.5 * s.config.skin_m;
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  StepCount k = 0;
  bool begun = false;
  while (k < n) {
    Clock::time_point t0 = Clock::now();
    if (!begun) {
      if (!s.started) {
        kick_drift_pass(s);
        const Clock::time_point t1 = Clock::now();
        s.times.kick_drift_s += seconds(t0, t1);
        t0 = t1;
      }
      s.started = false;
      ++s.step;
      s.time = static_cast<double>(s.step) * s.dt;
      s.cylinder_angle += s.omega * s.dt;
    }
    if (s.displacement_bound_m > half_skin) {
      rebuild_neighbours(s);
      s.times.rebuild_s += seconds(t0, Clock::now());
      ++s.times.rebuilds;
    }
    if constexpr (V::tangential_history) sync_touching(s);  // no-op unless the list was just loaded
    k = run_stretch<V>(s, k, n, begun);
  }
}

}  // namespace millsound::kernels

