// Cell binning, counting sort along cell order, half Verlet list build and history carry-over.
// Layout and index formulas: engine_state.hpp.
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine_state.hpp"
#include "variant.hpp"  // MILLSOUND_HOT_CLONES

namespace millsound::kernels {

namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<ParticleIndex>& order, std::size_t stride) {
  if (v.empty()) return;
  const std::size_t n = order.size();
  std::vector<T> out(n * stride);  // fresh buffer: capacity stays exactly n * stride
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t c = 0; c < stride; ++c) out[k * stride + c] = v[order[k] * stride + c];
  v.swap(out);
}

/// Neighbour cell coordinates of c along an axis (deduplicated; outside cells dropped on non-periodic axes).
int axis_neighbours(int c, int n, bool periodic, int out[3]) {
  int count = 0;
  for (int d = -1; d <= 1; ++d) {
    int v = c + d;
    if (periodic) v = (v + n) % n;
    else if (v < 0 || v >= n) continue;
    bool seen = false;
    for (int k = 0; k < count; ++k) seen |= out[k] == v;
    if (!seen) out[count++] = v;
  }
  return count;
}

int cell_coordinate(double x, const CellGrid& g, int axis) {
  const int c = static_cast<int>((x - g.lo[axis]) * g.inv_size[axis]);
  return std::clamp(c, 0, g.n[axis] - 1);
}

/// Row i of the half list: the partners j > i within r_i + r_j + skin, in stencil order (slab-axis neighbour,
/// then axis-1 neighbour, then axis-2 neighbour, each as axis_neighbours gives them; j ascending in a cell).
/// The pair pass adds the forces on i in this order, so it is part of the results. Cells that follow each
/// other along axis 2 are one contiguous particle range (cells are numbered axis 2 fastest), so the up to 27
/// cells are up to 9 x 3 ranges; every candidate of them is tested in one branch-free loop that writes it into
/// the row and moves the row's end only past the kept ones (about 1 in 7 is kept: a branch would mispredict).
/// One rebuild of the 3150-ball anchor bed on one thread: 1.45 ms with a loop over 27 cells and a branch per
/// candidate, 0.93 ms so (BM_FullStep's us_per_rebuild).
MILLSOUND_HOT_CLONES void scan_row(const EngineState& s, const std::vector<ParticleIndex>& cell_start, ParticleIndex i,
                                   std::vector<ParticleIndex>& out) {
  const CellGrid& g = s.grid;
  const DomainBox& box = s.config.domain;
  const ParticleArrays& p = s.p;
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const bool poly = s.features.polydisperse;
  const double* __restrict radius = poly ? p.radius.data() : nullptr;
  const double skin = s.config.skin_m, mono = s.mono_radius;
  const double xi = x[i], yi = y[i], zi = z[i];
  const double ri = poly ? radius[i] : mono;
  const double lx = s.box_length[0], ly = s.box_length[1], lz = s.box_length[2];
  const double hx = s.half_box[0], hy = s.half_box[1], hz = s.half_box[2];
  const double xyz[3] = {xi, yi, zi};
  const int axes[3] = {g.slab_axis, g.axis1, g.axis2};
  int nb[3][3], cnt[3];
  for (int k = 0; k < 3; ++k)
    cnt[k] = axis_neighbours(cell_coordinate(xyz[axes[k]], g, axes[k]), g.n[axes[k]], box.periodic[axes[k]], nb[k]);
  int run_lo[3], run_hi[3], runs = 0;  // axis-2 neighbours in their order, consecutive cells merged
  for (int c = 0; c < cnt[2]; ++c) {
    if (runs > 0 && nb[2][c] == run_hi[runs - 1] + 1) {
      run_hi[runs - 1] = nb[2][c];
    } else {
      run_lo[runs] = run_hi[runs] = nb[2][c];
      ++runs;
    }
  }
  // the candidate ranges j > i, in stencil order (at most 9 x 3)
  ParticleIndex range_lo[27], range_hi[27];
  int ranges = 0;
  std::size_t candidates = 0;
  for (int a = 0; a < cnt[0]; ++a)
    for (int b = 0; b < cnt[1]; ++b) {
      const CellIndex base = (static_cast<CellIndex>(nb[0][a]) * g.n[g.axis1] + nb[1][b]) * g.n[g.axis2];
      for (int r = 0; r < runs; ++r) {
        const ParticleIndex lo = std::max<ParticleIndex>(cell_start[base + run_lo[r]], i + 1);
        const ParticleIndex hi = cell_start[base + run_hi[r] + 1];
        if (lo >= hi) continue;
        range_lo[ranges] = lo;
        range_hi[ranges++] = hi;
        candidates += hi - lo;
      }
    }
  // distance test of every candidate, kept ones compacted branch-free straight into the row
  std::size_t m = out.size();
  out.resize(m + candidates);
  ParticleIndex* __restrict row = out.data();
  const double cut_sq = (ri + mono + skin) * (ri + mono + skin);
  for (int r = 0; r < ranges; ++r)
    for (ParticleIndex j = range_lo[r]; j < range_hi[r]; ++j) {
      // MEM: 3 doubles of j; FLOPS ~ 12 (the pair pass's test, with the skin)
      const double dx = min_image(xi - x[j], lx, hx), dy = min_image(yi - y[j], ly, hy);
      const double dz = min_image(zi - z[j], lz, hz);
      const double cut = poly ? ri + radius[j] + skin : 0.0;
      const double d_sq = dx * dx + dy * dy + dz * dz;
      row[m] = j;
      m += poly ? d_sq < cut * cut : d_sq < cut_sq;
    }
  out.resize(m);
}

/// The step's items and their order (engine_state.hpp, DETERMINISTIC PARALLEL FORCES) for n slabs.
void build_schedule(SlabSchedule& q, int n, bool periodic) {
  const bool wrap = periodic && n >= 3;  // row i of slab 0 reaches slab n-1 (j > i); n % 3 == 0 then
  q.colours = n == 1 ? 1 : (wrap ? 3 : 2);
  q.colour.assign(n, 0);
  for (int c = 0; c < n; ++c) q.colour[c] = static_cast<std::uint8_t>(c % q.colours);
  // writers of slab c: the items whose rows reach it
  auto writers = [&](int c, int out[3]) {
    int k = 0;
    out[k++] = c;
    if (c > 0) out[k++] = c - 1;
    if (wrap && c == n - 1) out[k++] = 0;
    return k;
  };
  auto written = [&](int item, int out[3]) {  // W(item)
    int k = 0;
    out[k++] = item;
    if (item + 1 < n) out[k++] = item + 1;
    if (wrap && item == 0) out[k++] = n - 1;
    return k;
  };
  q.after.assign(n, {-1, -1, -1});
  q.integrates.assign(n, {-1, -1});
  for (int item = 0; item < n; ++item) {
    int w[3], count = 0;
    const int nw = written(item, w);
    for (int a = 0; a < nw; ++a) {
      int by[3];
      const int nb = writers(w[a], by);
      for (int b = 0; b < nb; ++b) {
        const int other = by[b];
        if (other == item || q.colour[other] >= q.colour[item]) continue;
        bool seen = false;
        for (int k = 0; k < count; ++k) seen |= q.after[item][k] == other;
        if (seen) continue;
        if (count == SlabSchedule::kMaxAfter) throw std::logic_error("build_schedule: more than 3 items before one");
        q.after[item][count++] = other;
      }
    }
  }
  for (int c = 0; c < n; ++c) {
    int by[3];
    const int nb = writers(c, by);
    int last = by[0];
    for (int b = 1; b < nb; ++b) {
      if (q.colour[by[b]] == q.colour[last]) throw std::logic_error("build_schedule: two writers of a slab share a colour");
      if (q.colour[by[b]] > q.colour[last]) last = by[b];
    }
    auto& slot = q.integrates[last];
    if (slot[0] < 0) slot[0] = c;
    else if (slot[1] < 0) slot[1] = c;
    else throw std::logic_error("build_schedule: an item would run the particle pass of more than 2 slabs");
  }
  for (auto& v : q.by_colour) v.clear();
  for (int c = 0; c < n; ++c) q.by_colour[q.colour[c]].push_back(c);
}

}  // namespace

void setup_grid(EngineState& s) {
  CellGrid& g = s.grid;
  const DomainBox& box = s.config.domain;
  g.cutoff_m = list_cutoff_m(s.max_radius, s.config.skin_m);
  const double lo[3] = {box.lo.x, box.lo.y, box.lo.z};
  const double hi[3] = {box.hi.x, box.hi.y, box.hi.z};
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double length = hi[a] - lo[a];
    if (box.periodic[a] && length < min_periodic_length_m(s.max_radius, s.config.skin_m))
      throw std::invalid_argument("EngineConfig.domain: periodic axis " + std::to_string(a) + " has length " +
                                  std::to_string(length) + " m < 2 x (2 r_max + skin) = " +
                                  std::to_string(min_periodic_length_m(s.max_radius, s.config.skin_m)) +
                                  " m; minimum image needs a longer box or a smaller skin");
    g.n[a] = std::max(1, static_cast<int>(std::floor(length / g.cutoff_m)));
    g.lo[a] = lo[a];
    total *= g.n[a];
  }
  // keep the grid below 2^24 cells (64 MiB of cell_start) by coarsening uniformly; correctness is unaffected
  while (total > 16777216.0) {
    total = 1.0;
    for (int a = 0; a < 3; ++a) { g.n[a] = std::max(1, g.n[a] / 2); total *= g.n[a]; }
  }
  // slab axis: most cells (thin slabs: an item's particles and their partners stay close in memory, e.g. a long
  // periodic drum is cut across its axis), a non-periodic axis on a tie (no wrap-around pairs)
  int slab = 0;
  for (int a = 1; a < 3; ++a)
    if (g.n[a] > g.n[slab] || (g.n[a] == g.n[slab] && box.periodic[slab] && !box.periodic[a])) slab = a;
  if (box.periodic[slab] && g.n[slab] >= 3) g.n[slab] -= g.n[slab] % 3;  // colouring needs n % 3 == 0 there
  g.slab_axis = slab;
  g.axis1 = slab == 0 ? 1 : 0;
  g.axis2 = slab == 2 ? 1 : 2;
  for (int a = 0; a < 3; ++a) g.inv_size[a] = g.n[a] / (hi[a] - lo[a]);
  build_schedule(s.schedule, g.n[slab], box.periodic[slab]);
}

void resize_particle_arrays(EngineState& s, std::size_t n) {
  ParticleArrays& p = s.p;
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz})
    v->resize(n, 0.0);
  p.id.resize(n, 0);
  if (s.features.polydisperse)
    for (auto* v : {&p.radius, &p.mass, &p.inv_mass, &p.inv_inertia}) v->resize(n, 0.0);
  if (s.features.materials) p.material.resize(n, 0);
  s.wall_flags.resize(n, 0);
  for (std::size_t k = 0; k < s.slots.size(); ++k) {
    WallSlot& w = s.slots[k];
    if (s.features.tangential_history) w.history.resize(3 * n, 0.0);
    if (s.features.wall_events) {
      w.t_onset.resize(n, 0.0);
      w.peak_force.resize(n, 0.0f);
      if (static_cast<int>(k) == s.slot_lifters) w.wall.resize(n, 0);
    }
  }
}

void reorder_particles(EngineState& s, const std::vector<ParticleIndex>& order) {
  ParticleArrays& p = s.p;
  std::vector<std::function<void()>> jobs;  // one per array, run in parallel
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty,
                  &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    jobs.push_back([v, &order] { permute(*v, order, 1); });
  jobs.push_back([&] { permute(p.id, order, 1); });
  jobs.push_back([&] { permute(p.material, order, 1); });
  jobs.push_back([&] { permute(s.wall_flags, order, 1); });
  for (WallSlot& w : s.slots) {
    jobs.push_back([&w, &order] { permute(w.history, order, 3); });
    jobs.push_back([&w, &order] { permute(w.t_onset, order, 1); });
    jobs.push_back([&w, &order] { permute(w.peak_force, order, 1); });
    jobs.push_back([&w, &order] { permute(w.wall, order, 1); });
  }
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t k) { jobs[k](); });
}

void stash_pair_contacts(EngineState& s) {
  const std::size_t n = s.p.size();
  if (s.features.tangential_history && s.nl.row_start.size() == n + 1) {
    for (std::size_t i = 0; i < n; ++i)
      for (PairIndex k = s.nl.row_start[i]; k < s.nl.row_start[i + 1]; ++k) {
        const double* h = &s.nl.history[3 * k];
        if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0)
          s.pending_contacts.push_back({s.p.id[i], s.p.id[s.nl.partner[k]], {h[0], h[1], h[2]}});
      }
  }
  s.nl.row_start.clear();
  s.nl.partner.clear();
  s.nl.history.clear();
  s.nl.touching.clear();
}

void rebuild_neighbours(EngineState& s) {
  ParticleArrays& p = s.p;
  const std::size_t n = p.size();
  const std::size_t blocks = (n + kParticleBlock - 1) / kParticleBlock;
  auto for_blocks = [&](auto&& body) {  // body(first, last) over fixed particle blocks, in parallel
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t b = r.begin(); b < r.end(); ++b) body(b * kParticleBlock, std::min(n, (b + 1) * kParticleBlock));
    }, tbb::simple_partitioner());
  };
  // The springs of a valid list are carried by index through the re-sort (below); a list invalidated by
  // add/remove has already put them into pending_contacts by id.
  const bool carry_by_index = s.features.tangential_history && s.nl.row_start.size() == n + 1;
  NeighbourList old;
  if (carry_by_index) {
    old.row_start.swap(s.nl.row_start);
    old.partner.swap(s.nl.partner);
    old.history.swap(s.nl.history);
  }
  stash_pair_contacts(s);  // (nothing left to stash when carried by index) and invalidate the list
  const DomainBox& box = s.config.domain;
  const double lo[3] = {box.lo.x, box.lo.y, box.lo.z};
  const double hi[3] = {box.hi.x, box.hi.y, box.hi.z};
  std::vector<double>* coord[3] = {&p.x, &p.y, &p.z};
  static const char* outside[3] = {"x position outside the domain box", "y position outside the domain box",
                                   "z position outside the domain box"};
  for (int a = 0; a < 3; ++a) {
    std::vector<double>& c = *coord[a];
    const double length = hi[a] - lo[a];
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(c[i])) throw_guard(s, static_cast<ParticleIndex>(i), outside[a], c[i]);
      if (box.periodic[a]) {
        // Between rebuilds (every skin/2 of motion) a particle cannot travel 100 periods: a blow-up, and
        // wrapping a huge finite coordinate one period at a time would never end.
        if (std::fabs(c[i] - lo[a]) > 100.0 * length) throw_guard(s, static_cast<ParticleIndex>(i), outside[a], c[i]);
        while (c[i] >= hi[a]) c[i] -= length;
        while (c[i] < lo[a]) c[i] += length;
      } else if (c[i] < lo[a] || c[i] >= hi[a]) {
        throw_guard(s, static_cast<ParticleIndex>(i), outside[a], c[i]);
      }
    }
  }
  setup_grid(s);
  const CellGrid& g = s.grid;
  const std::size_t cells = static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2];
  // counting sort by cell (stable: equal cells keep index order)
  std::vector<CellIndex> cell_of(n);
  for_blocks([&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      const double xyz[3] = {p.x[i], p.y[i], p.z[i]};
      cell_of[i] = (static_cast<CellIndex>(cell_coordinate(xyz[g.slab_axis], g, g.slab_axis)) * g.n[g.axis1] +
                    cell_coordinate(xyz[g.axis1], g, g.axis1)) * g.n[g.axis2] +
                   cell_coordinate(xyz[g.axis2], g, g.axis2);
    }
  });
  std::vector<ParticleIndex> cell_start(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start[cell_of[i] + 1];
  for (std::size_t c = 0; c < cells; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<ParticleIndex> order(n);
  {
    std::vector<ParticleIndex> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = static_cast<ParticleIndex>(i);
  }
  reorder_particles(s, order);
  for_blocks([&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) s.index_of_id[p.id[i]] = static_cast<ParticleIndex>(i);
  });
  s.displacement_bound_m = 0.0;
  // slab ranges
  s.grid.slab_start.assign(g.n[g.slab_axis] + 1, 0);
  const std::size_t cells_per_slab = static_cast<std::size_t>(g.n[g.axis1]) * g.n[g.axis2];
  for (int c = 0; c <= g.n[g.slab_axis]; ++c) s.grid.slab_start[c] = cell_start[c * cells_per_slab];

  // half list in one pass: each block's rows (in stencil order -> deterministic) into a block buffer, then
  // the row starts (prefix) and one copy per block
  NeighbourList& nl = s.nl;
  nl.row_start.assign(n + 1, 0);
  std::vector<std::vector<ParticleIndex>> block_partners(blocks);
  for_blocks([&](std::size_t first, std::size_t last) {
    std::vector<ParticleIndex>& out = block_partners[first / kParticleBlock];
    for (std::size_t i = first; i < last; ++i) {
      const std::size_t before = out.size();
      scan_row(s, cell_start, static_cast<ParticleIndex>(i), out);
      nl.row_start[i + 1] = static_cast<PairIndex>(out.size() - before);
    }
  });
  for (std::size_t i = 0; i < n; ++i) nl.row_start[i + 1] += nl.row_start[i];
  nl.partner.resize(nl.row_start[n]);
  for_blocks([&](std::size_t first, std::size_t) {
    const std::vector<ParticleIndex>& in = block_partners[first / kParticleBlock];
    std::copy(in.begin(), in.end(), nl.partner.begin() + nl.row_start[first]);
  });
  block_partners.clear();
  if (s.features.tangential_history) {
    nl.history.assign(3 * nl.partner.size(), 0.0);
    nl.touching.assign(nl.partner.size(), 0);
    if (carry_by_index) {
      // new pair (i, j), i < j, was old pair (order[i], order[j]): in the old row of the smaller old index
      // (history antisymmetric: seen from the other particle it is -h). Not found: it has separated beyond
      // the old cutoff, so its spring is zero anyway.
      for_blocks([&](std::size_t first, std::size_t last) {
        for (std::size_t i = first; i < last; ++i) {
          const ParticleIndex oi = order[i];
          for (PairIndex k = nl.row_start[i]; k < nl.row_start[i + 1]; ++k) {
            const ParticleIndex oj = order[nl.partner[k]];
            const ParticleIndex row = std::min(oi, oj), other = std::max(oi, oj);
            for (PairIndex q = old.row_start[row]; q < old.row_start[row + 1]; ++q) {
              if (old.partner[q] != other) continue;
              const double* h = &old.history[3 * q];
              if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) {
                const double sign = row == oi ? 1.0 : -1.0;
                for (int c = 0; c < 3; ++c) nl.history[3 * k + c] = sign * h[c];
                nl.touching[k] = 1;
              }
              break;
            }
          }
        }
      });
    }
    for (const SavedContact& c : s.pending_contacts) {
      const ParticleIndex ia = c.a < s.index_of_id.size() ? s.index_of_id[c.a] : kInvalidIndex;
      const ParticleIndex ib = c.b < s.index_of_id.size() ? s.index_of_id[c.b] : kInvalidIndex;
      if (ia == kInvalidIndex || ib == kInvalidIndex) continue;  // a partner was removed
      const ParticleIndex i = std::min(ia, ib), j = std::max(ia, ib);
      const double sign = i == ia ? 1.0 : -1.0;  // history is antisymmetric: seen from j it is -h
      for (PairIndex k = nl.row_start[i]; k < nl.row_start[i + 1]; ++k)
        if (nl.partner[k] == j) {
          nl.history[3 * k] = sign * c.history.x;
          nl.history[3 * k + 1] = sign * c.history.y;
          nl.history[3 * k + 2] = sign * c.history.z;
          nl.touching[k] = c.history.x != 0.0 || c.history.y != 0.0 || c.history.z != 0.0;
          break;
        }
      // not found: the pair has separated beyond the cutoff, so its spring is zero anyway
    }
  }
  s.pending_contacts.clear();
  ++s.rebuild_count;
}

void sync_touching(EngineState& s) {
  NeighbourList& nl = s.nl;
  if (!s.features.tangential_history || nl.touching.size() == nl.partner.size()) return;
  nl.touching.resize(nl.partner.size());
  for (std::size_t k = 0; k < nl.partner.size(); ++k) {
    const double* h = &nl.history[3 * k];
    nl.touching[k] = (h[0] != 0.0) | (h[1] != 0.0) | (h[2] != 0.0);
  }
}

}  // namespace millsound::kernels
