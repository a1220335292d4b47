#pragma once
// The persistent thread team that runs the step sweep (pair_sweep.hpp, particle_pass.hpp) for a stretch of
// steps inside one TBB region, and run_steps, the step(n) of every variant (instantiated in variant_*.cpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <memory>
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

/// One stretch of steps run by a team of threads inside a single TBB region (a persistent team). A step is one
/// item per slab (engine_state.hpp, SlabSchedule): the pair pass of the slab's rows, then the particle pass of
/// the slabs it writes last. An item waits only for the items of lower colour that share a slab with it (a
/// flag per item holds the last step in which it was done), so there is no barrier between colours; the team
/// meets once per step, where the step's sums, guards and the rebuild test run (the serial part).
///
/// Each thread owns a contiguous run of slabs, the same in every step (cut by pair work + particles,
/// cut_team_runs), so it keeps working on the particles whose cache lines it already holds (with items handed
/// out first-come the particle pass once ran 2x slower per particle on two threads than on one, every block's
/// lines sitting in the other core's cache). It walks its run as a wavefront: in slab order, each item as soon
/// as the items it waits for in the run are done, so a step passes over memory once (colour by colour it would
/// pass once per colour: 2-3 times the traffic once the particles leave the caches). Every run starts at a
/// slab of colour 0, whose item waits for no other, and every thread walks left to right: a thread's first
/// item needs nothing of its left neighbour's step, and the neighbour's last item (the one that waits for it)
/// comes at the end of that neighbour's step. The lines of the slab on a boundary then cross between the
/// cores once each way per step, at different times (to the right thread as its step begins, back as the
/// left one's step ends); with the two threads walking away from their boundary both began the step there,
/// writing the same lines at once.
///
/// A thread claims an item by raising its claim flag to the step number. A run's leading items that wait
/// only for items of the same run, all but its last kClaimedOneByOne items, are its batch, claimed at once by
/// raising the run's batch flag: the owner claims its batch, runs it, then claims the rest of its run item
/// by item, then what is left of the others' runs from the end of their walks, and their batches if their
/// owners have not begun the step (a thread that was descheduled loses its tail, or its whole run, to the
/// others). One claim per batch instead of one per item: a claim is a locked instruction, which waits for
/// the thread's stores to lines the other core holds (far placement, 3150 balls, 2 threads: the team's own
/// time 9.6 -> 6.7 us of thread time per step). The owner marks how far into its run it has claimed
/// (RunProgress), and a thread taking leftovers stops there: reading the flags of the items the owner already
/// holds pulls their lines away from it, and its claims in the next step wait for them (perf, 3150 balls, 2
/// threads: the owner's claims took 9.6 us of thread time per step with every flag read, 6.8 us with the
/// mark). An item whose predecessor is not done yet claims and runs that predecessor (or the batch holding
/// it) itself if nobody has, else spins on its flag: a batch's items wait for nothing outside it and come
/// after what they wait for in it, so whoever holds a batch runs it without waiting; every other wait is on
/// an item a running thread holds, and waits go to strictly lower colours, so no wait can hang, whatever
/// number of threads TBB actually starts (it guarantees none).
/// A thread that has found every item claimed reports how many it ran; the report that completes the step's
/// count runs the serial part and opens the next step. Which thread runs an item never changes a result: the
/// items of a step add to each particle in the fixed colour order, and their sums are added in slab order
/// afterwards. One region per stretch (a stretch ends at a rebuild, at the last step or on an error).
///
/// The first step of a step(n) call begins with the opening kick and drift of every particle (the later
/// steps' run inside the particle pass): the stretch then opens with a prologue step in which each item kicks
/// and drifts its own slab, so each particle is moved by the thread that owns it (a plain parallel loop hands
/// its blocks to whichever thread comes). The serial part after the prologue adds the drift to the
/// displacement bound and stops the stretch if the list must be rebuilt first.
struct StepTeam {
  static constexpr std::uint32_t kStop = 0xFFFFFFFFu;
  static constexpr int kMaxThreads = 64;
  static constexpr std::uint32_t kTimingEvery = 8;  // item times are sampled on every 8th step (PhaseTimes)
  struct alignas(64) ItemFlags {
    std::atomic<std::uint32_t> claimed{0};  // the last step in which the item was claimed (steps count from 1)
    std::atomic<std::uint32_t> done{0};     // the last step in which it was done
  };
  /// What the serial part needs of every step but the last of a call, folded by each thread over the items
  /// it ran: maxima and counts, exact in any order. The per-slab results (sums in slab order, the first guard
  /// in slab order, events) it reads only when a step needs them, so in most steps it reads one line per
  /// thread instead of every slab's result lines, whose owners would then wait to write them again.
  struct alignas(64) ThreadSums {
    double fastest_sq = 0.0;  // largest squared speed of the next step's drift
    std::uint64_t pair_contacts = 0, wall_contacts = 0;
    bool flagged = false;  // a guard of an item fired (the serial part then finds the first in slab order)
    bool events = false;   // an item recorded wall-contact onsets or ends
  };
  struct alignas(64) RunProgress {
    std::atomic<std::uint64_t> mark{0};  // (step << 32) | positions of its run the owner has claimed (or passed)
    std::atomic<std::uint32_t> batch_claimed{0};  // the last step in which the run's batch was claimed
  };
  /// Items at the end of a run claimed one by one (the others' leftovers); the ones before them, whose items
  /// wait only for items of the same run, are the run's batch, claimed at once.
  static constexpr std::uint32_t kClaimedOneByOne = 3;
  std::atomic<std::uint32_t> open{0};  // the open step (kStop: the stretch is over)
  alignas(64) std::atomic<std::uint32_t> completed{0};  // items of the open step reported done
  std::atomic<bool> failed{false};
  std::exception_ptr error;  // written once, by the thread that set `failed`
  int threads = 1;
  std::uint32_t items = 1;
  std::vector<int> order;             // thread r's run in its walking order: order[extent[r] .. extent[r+1]-1]
  std::vector<std::uint32_t> extent;  // threads + 1
  std::unique_ptr<ItemFlags[]> flags;  // per item (slab)
  std::unique_ptr<RunProgress[]> progress;  // per thread
  std::vector<std::uint32_t> batch;   // per thread: the first batch[r] positions of its walking order
  std::vector<int> batch_of;          // per item: the run whose batch holds it, -1 if claimed one by one
  std::unique_ptr<ThreadSums[]> sums;        // per thread; zeroed by the serial part once read
  bool prologue = false;  // step 1 is the opening kick and drift of step k (the items' own slabs)
  StepCount first_step = 0;  // the engine's number of the step the stretch begins with
  std::chrono::steady_clock::time_point start;  // of the stretch
  double prologue_s = 0.0;                      // wall time from the start to the prologue's end (kick_drift_s)
  std::atomic<double> pairs_s{0.0}, particles_s{0.0};  // sampled item times (thread-seconds)
  std::atomic<double> item_waits_s{0.0}, step_waits_s{0.0};  // sampled spinning (thread-seconds)
  double serial_s = 0.0;  // sampled serial part (written only by it)
  std::atomic<double> team_s{0.0};  // sampled thread time in claims, marks, leftover scans and reports
  std::atomic<std::uint64_t> taken{0};  // items a thread took from the others' runs after its own (balance)
  // written only by the serial part (published by the release store to `open`)
  StepCount k = 0, n = 0;
  bool begun_next = false;  // the stretch stopped with step k begun (rebuild due)

  /// Whether the times of (team) step `step` are sampled: the engine's steps numbered a multiple of
  /// kTimingEvery, so one in kTimingEvery over a run whatever the lengths of its step(n) calls and stretches
  /// (sampling the stretch's own 8th, 16th, ... steps sampled 2 of every 20 steps in calls of 20).
  bool sampled(std::uint32_t step) const {
    if (prologue && step == 1) return false;
    return (first_step + step - 1 - (prologue ? 1 : 0)) % kTimingEvery == 0;
  }
  void open_step(std::uint32_t step) {  // serial part only
    completed.store(0, std::memory_order_relaxed);
    open.store(step, std::memory_order_release);
  }
  /// Claims `item` for `step` unless claimed in this step or a later one (a thread still scanning a step
  /// whose items are all done must not take an item of the next one).
  bool claim(int item, std::uint32_t step) { return raise(flags[item].claimed, step); }
  /// Claims run r's batch for `step` (the same rule).
  bool claim_batch(int r, std::uint32_t step) { return raise(progress[r].batch_claimed, step); }
  static bool raise(std::atomic<std::uint32_t>& c, std::uint32_t step) {
    std::uint32_t seen = c.load(std::memory_order_relaxed);
    while (seen < step)
      if (c.compare_exchange_weak(seen, step, std::memory_order_acq_rel, std::memory_order_relaxed)) return true;
    return false;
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

template <class V>
void run_team_batch(EngineState& s, StepTeam& t, std::uint32_t step, int r, std::uint32_t& ran, double* times,
                    StepTeam::ThreadSums& mine, int me);

/// Item `slab` of step `step`, claimed by the caller: makes sure the items it comes after are done (running
/// those nobody has claimed yet), runs the pair pass of the slab's rows and the particle pass of the slabs it
/// writes last, marks it done. `ran` counts the items this thread (`me`) ran; `times` (if given: a sampled
/// step) gets their times, and so does the item's PhaseTimes::item_times entry.
template <class V>
void run_team_item(EngineState& s, StepTeam& t, std::uint32_t step, int slab, std::uint32_t& ran, double* times,
                   StepTeam::ThreadSums& mine, int me) {
  using Clock = std::chrono::steady_clock;
  if (t.prologue && step == 1) {  // the opening kick and drift of the slab's particles: no item comes first
    const double fastest_sq = kick_drift_range(s, s.grid.slab_start[slab], s.grid.slab_start[slab + 1]);
    mine.fastest_sq = std::max(mine.fastest_sq, fastest_sq);
    t.flags[slab].done.store(step, std::memory_order_release);
    ++ran;
    return;
  }
  const SlabSchedule& q = s.schedule;
  for (int other : q.after[slab]) {
    if (other < 0) break;
    int spins = 0;
    while (t.flags[other].done.load(std::memory_order_acquire) < step) {
      const int v = t.batch_of[other];
      if (v >= 0 && t.claim_batch(v, step)) {
        run_team_batch<V>(s, t, step, v, ran, times, mine, me);
      } else if (v < 0 && t.claim(other, step)) {
        run_team_item<V>(s, t, step, other, ran, times, mine, me);
      } else {
        const Clock::time_point w0 = times ? Clock::now() : Clock::time_point{};
        spin_wait(spins);
        if (times) times[2] += std::chrono::duration<double>(Clock::now() - w0).count();
      }
    }
  }
  try {
    Clock::time_point t0, t1;
    if (times) t0 = Clock::now();
    pair_slab<V>(s, slab, s.slab_results[slab]);
    if (times) t1 = Clock::now();
    const bool last_step = t.k + 1 >= t.n;
    for (int c : q.integrates[slab]) {
      if (c < 0) break;
      if (last_step) particle_slab<V, PassMode::finish>(s, c, s.particle_results[c]);
      else particle_slab<V, PassMode::finish_and_start_next>(s, c, s.particle_results[c]);
    }
    if (times) {
      const Clock::time_point t2 = Clock::now();
      const double pair_s = std::chrono::duration<double>(t1 - t0).count();
      const double particles_s = std::chrono::duration<double>(t2 - t1).count();
      times[0] += pair_s;
      times[1] += particles_s;
      ItemTimes& it = s.times.item_times[slab];  // (only this item's runner writes it in a step)
      it.pair_s += pair_s;
      it.particles_s += particles_s;
      ++it.runs;
      it.taken += it.owner != me;
    }
    const SlabResult& r = s.slab_results[slab];
    mine.pair_contacts += r.contacts;
    mine.flagged |= r.max_overlap_ratio > s.config.max_overlap_ratio;
    for (int c : q.integrates[slab]) {
      if (c < 0) break;
      const ParticleResult& b = s.particle_results[c];
      mine.fastest_sq = std::max(mine.fastest_sq, b.max_speed_sq);
      mine.wall_contacts += b.wall_contacts;
      mine.flagged |= b.bad_particle != kInvalidIndex;
      mine.events |= !b.onsets.empty() || !b.ends.empty();
    }
  } catch (...) {
    t.fail();
  }
  t.flags[slab].done.store(step, std::memory_order_release);
  ++ran;
}

/// Run r's batch of step `step`, claimed by the caller: its items in walking order, each waiting only for
/// items before it in the batch (cut_team_runs), so none of them waits at all.
template <class V>
void run_team_batch(EngineState& s, StepTeam& t, std::uint32_t step, int r, std::uint32_t& ran, double* times,
                    StepTeam::ThreadSums& mine, int me) {
  for (std::uint32_t q = t.extent[r]; q < t.extent[r] + t.batch[r]; ++q)
    run_team_item<V>(s, t, step, t.order[q], ran, times, mine, me);
}

/// Serial part after the last item of `step`; returns the step to open (StepTeam::kStop ends the stretch).
inline std::uint32_t after_team_step(EngineState& s, StepTeam& t, std::uint32_t step) {
  if (t.failed) return StepTeam::kStop;
  using Clock = std::chrono::steady_clock;
  const bool timed = t.sampled(step);
  const Clock::time_point t0 = timed ? Clock::now() : Clock::time_point{};
  StepTeam::ThreadSums all;  // the threads' sums (each thread that ran an item published its own by its report)
  for (int r = 0; r < t.threads; ++r) {
    StepTeam::ThreadSums& one = t.sums[r];
    all.fastest_sq = std::max(all.fastest_sq, one.fastest_sq);
    all.pair_contacts += one.pair_contacts;
    all.wall_contacts += one.wall_contacts;
    all.flagged |= one.flagged;
    all.events |= one.events;
    one = StepTeam::ThreadSums{};  // (open_step's release store publishes the zeros)
  }
  if (t.prologue && step == 1) {  // the opening drift's displacement; the list may have to be rebuilt first
    add_drift_to_bound(s, all.fastest_sq);
    t.prologue_s = std::chrono::duration<double>(Clock::now() - t.start).count();
    if (rebuild_due(s)) {
      t.begun_next = true;  // step k has begun; it runs after the rebuild, in a stretch of its own
      return StepTeam::kStop;
    }
    return step + 1;
  }
  s.started = t.k + 1 < t.n;
  if (all.flagged || !s.started) {
    // the call's last step (its monitors: sums in slab order) or a guard fired (the first in slab order)
    try {
      finish_step(s, s.started);
    } catch (...) {
      t.fail();
      return StepTeam::kStop;
    }
  } else {
    if (all.events) append_wall_events(s);
    add_drift_to_bound(s, all.fastest_sq);  // the opening drift of the next step
  }
  if (timed) {
    t.serial_s += std::chrono::duration<double>(Clock::now() - t0).count();
    ++s.times.sampled_steps;
  }
  ++s.times.steps;
  s.times.items += t.items;
  s.times.pair_contacts += all.pair_contacts;
  s.times.wall_contacts += all.wall_contacts;
  if (++t.k == t.n) return StepTeam::kStop;
  // the next step begins (its opening kick and drift ran in the particle passes)
  s.started = false;
  ++s.step;
  s.time = static_cast<double>(s.step) * s.dt;
  s.cylinder_angle += s.omega * s.dt;
  if (rebuild_due(s) || step + 1 == StepTeam::kStop) {
    t.begun_next = true;  // rebuild outside the stretch (or a new stretch before the step numbers wrap)
    return StepTeam::kStop;
  }
  return step + 1;
}

/// What every thread of the team runs.
template <class V>
void team_worker(EngineState& s, StepTeam& t) {
  using Clock = std::chrono::steady_clock;
  const int index = tbb::this_task_arena::current_thread_index();
  const int me = index >= 0 ? index % t.threads : 0;  // stable per thread: the same slabs every step
  double times[3] = {0.0, 0.0, 0.0};  // pair passes, particle passes, waits for items (sampled steps)
  double step_waits = 0.0;           // waits for the step after a sampled one
  double team = 0.0;                 // claims, marks, leftover scans, reports (sampled steps; not the serial part)
  StepTeam::ThreadSums& sums = t.sums[me];
  std::uint32_t next = 1;
  for (;;) {
    const bool timed_wait = next > 1 && t.sampled(next - 1);  // the previous step was sampled
    const Clock::time_point w0 = timed_wait ? Clock::now() : Clock::time_point{};
    std::uint32_t step = t.open.load(std::memory_order_acquire);
    int spins = 0;
    while (step < next) {
      spin_wait(spins);
      step = t.open.load(std::memory_order_acquire);
    }
    if (timed_wait) step_waits += std::chrono::duration<double>(Clock::now() - w0).count();
    if (step == StepTeam::kStop) break;
    double* timing = t.sampled(step) ? times : nullptr;
    const Clock::time_point b0 = timing ? Clock::now() : Clock::time_point{};
    const double in_items0 = times[0] + times[1] + times[2];  // (the team's time = the loop's less its items')
    std::uint32_t ran = 0;
    const std::uint64_t stamp = static_cast<std::uint64_t>(step) << 32;
    // the own run, in walking order: the batch at once (unless a waiter took it), then the rest one by one
    if (t.batch[me] > 0) {
      const bool claimed = t.claim_batch(me, step);
      t.progress[me].mark.store(stamp | t.batch[me], std::memory_order_release);
      if (claimed) run_team_batch<V>(s, t, step, me, ran, timing, sums, me);
    }
    for (std::uint32_t q = t.extent[me] + t.batch[me]; q < t.extent[me + 1]; ++q) {
      const bool claimed = t.claim(t.order[q], step);
      t.progress[me].mark.store(stamp | (q + 1 - t.extent[me]), std::memory_order_release);
      if (claimed) run_team_item<V>(s, t, step, t.order[q], ran, timing, sums, me);
    }
    const std::uint32_t own = ran;
    for (int r = 1; r < t.threads; ++r) {  // the others' leftovers, from the end of their walks
      const int v = (me + r) % t.threads;
      bool owner_started = false;
      for (std::uint32_t q = t.extent[v + 1]; q-- > t.extent[v] + t.batch[v];) {
        const std::uint64_t mark = t.progress[v].mark.load(std::memory_order_acquire);
        const std::uint32_t passed = (mark >> 32) == step ? static_cast<std::uint32_t>(mark) : 0;
        owner_started = passed > 0;
        if (q < t.extent[v] + passed) break;  // the owner holds the rest
        if (t.claim(t.order[q], step)) run_team_item<V>(s, t, step, t.order[q], ran, timing, sums, me);
      }
      // a batch nobody has claimed (its owner has not begun the step: descheduled, or never started by TBB)
      if (t.batch[v] > 0 && !owner_started && t.claim_batch(v, step)) run_team_batch<V>(s, t, step, v, ran, timing, sums, me);
    }
    if (ran > own) t.taken.fetch_add(ran - own, std::memory_order_relaxed);
    // every item is claimed: report; the report that completes the step runs the serial part
    const bool completes = ran > 0 && t.completed.fetch_add(ran, std::memory_order_acq_rel) + ran == t.items;
    if (timing) team += std::chrono::duration<double>(Clock::now() - b0).count() - (times[0] + times[1] + times[2] - in_items0);
    if (completes) t.open_step(after_team_step(s, t, step));
    next = step + 1;
  }
  if (times[0] + times[1] > 0.0) {
    t.pairs_s.fetch_add(times[0] * StepTeam::kTimingEvery, std::memory_order_relaxed);
    t.particles_s.fetch_add(times[1] * StepTeam::kTimingEvery, std::memory_order_relaxed);
    t.item_waits_s.fetch_add(times[2] * StepTeam::kTimingEvery, std::memory_order_relaxed);
  }
  if (step_waits > 0.0) t.step_waits_s.fetch_add(step_waits * StepTeam::kTimingEvery, std::memory_order_relaxed);
  if (team > 0.0) t.team_s.fetch_add(team * StepTeam::kTimingEvery, std::memory_order_relaxed);
}

/// Gives each thread a contiguous run of slabs, cut where the cumulative work (list entries + particles)
/// splits evenly, moved to the nearer slab of colour 0 (whose item waits for none: the run's first item
/// then needs nothing of the left neighbour's step), and orders each run as a wavefront from left to right:
/// each item as soon as the items it waits for inside the run are placed (items outside the run are the
/// neighbours'). A run too short to hold a slab of colour 0 beyond the previous cut keeps the even cut (any
/// cut and order are correct; this one only avoids waits). Records each slab's owner in PhaseTimes::item_times.
inline void cut_team_runs(EngineState& s, StepTeam& t) {
  const int P = t.threads;
  const int slabs = static_cast<int>(t.items);
  const PairIndex* rs = s.nl.row_start.data();
  auto work = [&](int slab) {
    const ParticleIndex b = s.grid.slab_start[slab], e = s.grid.slab_start[slab + 1];
    return static_cast<double>(rs[e] - rs[b]) + static_cast<double>(e - b);
  };
  std::vector<double> before(static_cast<std::size_t>(slabs) + 1, 0.0);  // work of slabs 0 .. k-1
  for (int k = 0; k < slabs; ++k) before[k + 1] = before[k] + work(k);
  const double total = before[slabs];
  const int colours = s.schedule.colours;
  std::array<int, StepTeam::kMaxThreads + 1> cut{};  // thread r: slabs cut[r] .. cut[r+1]-1
  int c = 0;
  for (int r = 1; r < P; ++r) {
    const double target = total * r / P;
    while (c < slabs && before[c] + 0.5 * work(c) < target) ++c;
    const int lo = c - c % colours, hi = lo + colours;  // the colour-0 slabs around the even cut
    const bool lo_ok = lo > cut[r - 1], hi_ok = hi < slabs;
    const double lo_off = std::abs(before[lo] - target), hi_off = hi_ok ? std::abs(before[hi] - target) : 0.0;
    if (lo_ok && (!hi_ok || lo_off <= hi_off)) c = lo;
    else if (hi_ok) c = hi;
    cut[r] = c;
  }
  cut[P] = slabs;
  std::vector<ItemTimes>& items = s.times.item_times;
  if (items.size() != static_cast<std::size_t>(slabs)) items.assign(static_cast<std::size_t>(slabs), ItemTimes{});
  for (int r = 0; r < P; ++r)
    for (int slab = cut[r]; slab < cut[r + 1]; ++slab) items[slab].owner = r;
  t.order.clear();
  t.extent.assign(static_cast<std::size_t>(P + 1), 0);
  t.batch.assign(static_cast<std::size_t>(P), 0);
  t.batch_of.assign(static_cast<std::size_t>(slabs), -1);
  std::vector<char> placed(static_cast<std::size_t>(slabs), 0);
  for (int r = 0; r < P; ++r) {
    t.extent[r] = static_cast<std::uint32_t>(t.order.size());
    const int a = cut[r], b = cut[r + 1];
    auto ready = [&](int item) {
      for (int other : s.schedule.after[item])
        if (other >= a && other < b && !placed[other]) return false;
      return true;
    };
    std::vector<int> waiting;
    auto place = [&](int item) {
      t.order.push_back(item);
      placed[item] = 1;
      for (bool again = true; again;) {  // place whatever waited for it
        again = false;
        for (std::size_t w = 0; w < waiting.size(); ++w)
          if (ready(waiting[w])) {
            const int next = waiting[w];
            waiting.erase(waiting.begin() + static_cast<std::ptrdiff_t>(w));
            t.order.push_back(next);
            placed[next] = 1;
            again = true;
            break;
          }
      }
    };
    for (int k = 0; k < b - a; ++k) {
      const int item = a + k;
      if (ready(item)) place(item);
      else waiting.push_back(item);
    }
    if (!waiting.empty()) throw std::logic_error("cut_team_runs: an item of a run never became ready");
    // the batch: the leading items that wait only for items of the run (placed before them), less the last
    // kClaimedOneByOne of the run
    std::uint32_t m = 0;
    const std::uint32_t length = static_cast<std::uint32_t>(t.order.size()) - t.extent[r];
    while (m < length) {
      bool inside = true;
      for (int other : s.schedule.after[t.order[t.extent[r] + m]])
        if (other >= 0 && (other < a || other >= b)) inside = false;
      if (!inside) break;
      ++m;
    }
    t.batch[r] = std::min(m, length > StepTeam::kClaimedOneByOne ? length - StepTeam::kClaimedOneByOne : 0u);
    for (std::uint32_t k = 0; k < t.batch[r]; ++k) t.batch_of[t.order[t.extent[r] + k]] = r;
  }
  t.extent[P] = static_cast<std::uint32_t>(t.order.size());
}

/// Steps k .. n-1 of a step(n) call, step k begun and the list fresh, until a rebuild is due, the last step or
/// an error. Returns the next step; `begun` says whether that step has already begun.
template <class V>
StepCount run_stretch(EngineState& s, StepCount k, StepCount n, bool& begun, bool prologue) {
  using Clock = std::chrono::steady_clock;
  StepTeam t;
  t.k = k;
  t.n = n;
  t.prologue = prologue;
  t.first_step = s.step;
  const int slabs = s.grid.n[s.grid.slab_axis];
  s.slab_results.resize(static_cast<std::size_t>(slabs));
  s.particle_results.resize(static_cast<std::size_t>(slabs));
  t.items = static_cast<std::uint32_t>(slabs);
  int threads = tbb::this_task_arena::max_concurrency();
  threads = std::min<int>(threads, static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  t.threads = std::clamp(threads, 1, std::min(StepTeam::kMaxThreads, slabs));
  t.flags = std::make_unique<StepTeam::ItemFlags[]>(static_cast<std::size_t>(slabs));
  t.progress = std::make_unique<StepTeam::RunProgress[]>(static_cast<std::size_t>(t.threads));
  t.sums = std::make_unique<StepTeam::ThreadSums[]>(static_cast<std::size_t>(t.threads));
  cut_team_runs(s, t);
  const Clock::time_point start = Clock::now();
  t.start = start;
  t.open_step(1);
  if (t.threads == 1) {
    team_worker<V>(s, t);
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, t.threads, 1),
                      [&](const tbb::blocked_range<int>&) { team_worker<V>(s, t); }, tbb::simple_partitioner());
  }
  s.times.kick_drift_s += t.prologue_s;
  s.times.stepping_s += std::chrono::duration<double>(Clock::now() - start).count() - t.prologue_s;
  s.times.pairs_s += t.pairs_s.load();
  s.times.particles_s += t.particles_s.load();
  s.times.item_waits_s += t.item_waits_s.load();
  s.times.step_waits_s += t.step_waits_s.load();
  s.times.serial_s += t.serial_s * StepTeam::kTimingEvery;
  s.times.team_s += t.team_s.load();
  s.times.items_taken += t.taken.load();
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
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  StepCount k = 0;
  bool begun = false;
  while (k < n) {
    const Clock::time_point t0 = Clock::now();
    bool prologue = false;  // step k's opening kick and drift are still to do (in the stretch's prologue)
    if (!begun) {
      prologue = !s.started;
      s.started = false;
      ++s.step;
      s.time = static_cast<double>(s.step) * s.dt;
      s.cylinder_angle += s.omega * s.dt;
    }
    if (!prologue && rebuild_due(s)) {  // (after a prologue, its serial part tests this)
      rebuild_neighbours(s);
      s.times.rebuild_s += seconds(t0, Clock::now());
      ++s.times.rebuilds;
    }
    if constexpr (V::tangential_history) sync_touching(s);  // no-op unless the list was just loaded
    k = run_stretch<V>(s, k, n, begun, prologue);
  }
}

}  // namespace millsound::kernels

