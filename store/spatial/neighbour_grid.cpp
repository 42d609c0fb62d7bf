// The uniform grid of bounded neighbour queries; see store/spatial/neighbour_grid.h.
#include "store/spatial/neighbour_grid.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

namespace hv {
namespace {

constexpr int kBits = 21;  // per axis: cells within +-2^20 of the origin
constexpr int32_t kOffset = 1 << (kBits - 1);
constexpr int32_t kLimit = (1 << kBits) - 1;

// floor(v / side) offset to [0, 2^21); NaN goes to 0.
int32_t coordinate(float v, double inv_side) {
  const double c = std::floor(static_cast<double>(v) * inv_side) + kOffset;
  return c >= 0 ? (c <= kLimit ? static_cast<int32_t>(c) : kLimit) : 0;
}

uint64_t row_key(uint64_t y, uint64_t z) { return z << kBits | y; }

uint64_t slot_of(uint64_t key, uint64_t mask) { return (key * 0x9E3779B97F4A7C15ull >> 20) & mask; }

}  // namespace

NeighbourGrid::NeighbourGrid(const float* xyz, size_t stride_bytes, size_t n, double side)
    : side_(side) {
  const double inv = 1.0 / side;
  const char* base = reinterpret_cast<const char*>(xyz);
  auto at = [&](size_t i) { return reinterpret_cast<const float*>(base + i * stride_bytes); };
  // Sort by (z, y, x) cell: a row of cells along x is then one run of points.
  std::vector<std::pair<uint64_t, uint32_t>> order(n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = at(i);
    const uint64_t key =
        row_key(coordinate(p[1], inv), coordinate(p[2], inv)) << kBits | coordinate(p[0], inv);
    order[i] = {key, static_cast<uint32_t>(i)};
  }
  std::sort(order.begin(), order.end());
  size_t cells = 0, rows = 0;
  for (size_t k = 0; k < n; ++k) {
    cells += k == 0 || order[k].first != order[k - 1].first;
    rows += k == 0 || order[k].first >> kBits != order[k - 1].first >> kBits;
  }
  cell_x_.reserve(cells), cell_begin_.reserve(cells + 1), row_key_.reserve(rows),
      row_begin_.reserve(rows + 1);
  xyz_.resize(3 * n);
  index_.resize(n);
  uint64_t last = ~uint64_t{0};
  for (size_t k = 0; k < n; ++k) {
    const auto [key, i] = order[k];
    std::memcpy(&xyz_[3 * k], at(i), 3 * sizeof(float));
    index_[k] = i;
    if (key == last) continue;
    if (last == ~uint64_t{0} || key >> kBits != last >> kBits) {
      row_key_.push_back(key >> kBits);
      row_begin_.push_back(static_cast<uint32_t>(cell_x_.size()));
    }
    cell_x_.push_back(static_cast<int32_t>(key & kLimit));
    cell_begin_.push_back(static_cast<uint32_t>(k));
    last = key;
  }
  cell_begin_.push_back(static_cast<uint32_t>(n));
  row_begin_.push_back(static_cast<uint32_t>(cell_x_.size()));
  uint64_t capacity = 16;
  while (capacity < 2 * row_key_.size()) capacity *= 2;
  mask_ = capacity - 1;
  slots_.assign(capacity, 0);
  for (size_t r = 0; r < row_key_.size(); ++r) {
    uint64_t s = slot_of(row_key_[r], mask_);
    while (slots_[s] != 0) s = (s + 1) & mask_;
    slots_[s] = static_cast<uint32_t>(r + 1);
  }
}

NeighbourGrid::Cell NeighbourGrid::cell(size_t c) const {
  const size_t row =
      std::upper_bound(row_begin_.begin(), row_begin_.end(), static_cast<uint32_t>(c)) -
      row_begin_.begin() - 1;
  const uint64_t key = row_key_[row];
  return Cell{cell_x_[c], static_cast<int32_t>(key & kLimit), static_cast<int32_t>(key >> kBits)};
}

size_t NeighbourGrid::find_row(uint64_t key) const {
  for (uint64_t s = slot_of(key, mask_);; s = (s + 1) & mask_) {
    const uint32_t r = slots_[s];
    if (r == 0) return SIZE_MAX;
    if (row_key_[r - 1] == key) return r - 1;
  }
}

void NeighbourGrid::gather(Cell c, int reach, Candidates* out) const {
  const int32_t x0 = c.x - reach, x1 = c.x + reach;
  const bool same_rows = out->grid_ == this && out->reach_ == reach && out->at_.y == c.y &&
                         out->at_.z == c.z && out->at_.x <= c.x;
  if (!same_rows) {
    out->grid_ = this, out->reach_ = reach;
    out->runs_.clear();
    for (int32_t z = c.z - reach; z <= c.z + reach; ++z) {
      for (int32_t y = c.y - reach; y <= c.y + reach; ++y) {
        const size_t row = z < 0 || y < 0 || z > kLimit || y > kLimit || index_.empty()
                               ? SIZE_MAX
                               : find_row(row_key(y, z));
        if (row == SIZE_MAX) continue;
        out->runs_.push_back(
            {static_cast<uint32_t>(row), y - c.y, z - c.z, row_begin_[row], row_begin_[row]});
      }
    }
  }
  out->at_ = c;
  // Each row's cells from x0 to x1 are one run of points; both ends only move right.
  for (Candidates::Run& run : out->runs_) {
    const uint32_t end = row_begin_[run.row + 1];
    while (run.lo != end && cell_x_[run.lo] < x0) ++run.lo;
    if (run.hi < run.lo) run.hi = run.lo;
    while (run.hi != end && cell_x_[run.hi] <= x1) ++run.hi;
  }
}

size_t NeighbourGrid::Candidates::size() const {
  size_t n = 0;
  for (const Run& run : runs_) n += grid_->cell_begin_[run.hi] - grid_->cell_begin_[run.lo];
  return n;
}

size_t NeighbourGrid::Candidates::knn_within(const float* p, size_t k, float r2, uint32_t* idx,
                                             float* d2) const {
  if (k == 0 || grid_ == nullptr) return 0;
  const NeighbourGrid& g = *grid_;
  const float px = p[0], py = p[1], pz = p[2];
  // A cell is scanned only if its cube comes within the bound (r2, or the k-th distance
  // once k are found) of p. gap[a][reach + d]: the squared distance from p to the slab of
  // cells d from the gathered cell along axis a (0 for d = 0, and wherever the edge cells
  // that hold the far points are within reach). The slack covers the rounding of p's
  // offsets in its cell.
  constexpr double kSlack = 1 + 1e-5;
  constexpr int kMaxReach = 8;
  const int reach = reach_;
  double gap[3][2 * kMaxReach + 1];
  const bool prune = reach <= kMaxReach;
  if (prune) {
    const double side = g.side_;
    const int32_t at[3] = {at_.x, at_.y, at_.z};
    for (int a = 0; a < 3; ++a) {
      const bool edge = at[a] - reach <= 0 || at[a] + reach >= kLimit;
      const double lo = (at[a] - kOffset) * side, v = p[a];
      const double below = std::max(0.0, v - lo), above = std::max(0.0, lo + side - v);
      gap[a][reach] = 0;
      for (int d = 1; d <= reach; ++d) {
        const double b = edge ? 0.0 : std::max(0.0, below - (d - 1) * side),
                     u = edge ? 0.0 : std::max(0.0, above + (d - 1) * side);
        gap[a][reach - d] = b * b, gap[a][reach + d] = u * u;
      }
    }
  }
  const float* xyz = g.xyz_.data();
  const uint32_t* index = g.index_.data();
  const uint32_t* cell_begin = g.cell_begin_.data();
  const int32_t* cell_x = g.cell_x_.data();
  size_t n = 0;
  double bound = r2 * kSlack;
  for (const Run& run : runs_) {
    const double gyz = prune ? gap[1][reach + run.dy] + gap[2][reach + run.dz] : 0.0;
    if (gyz > bound) continue;
    // The row's cells in reach along x, trimmed at both ends to those within the bound
    // (x is sorted, so the gap falls then rises along the run).
    uint32_t lo = run.lo, hi = run.hi;
    if (prune) {
      while (lo < hi && gyz + gap[0][reach + cell_x[lo] - at_.x] > bound) ++lo;
      while (hi > lo && gyz + gap[0][reach + cell_x[hi - 1] - at_.x] > bound) --hi;
    }
    const float* q = xyz + 3 * size_t{cell_begin[lo]};
    for (uint32_t j = cell_begin[lo], e = cell_begin[hi]; j < e; ++j, q += 3) {
      const float dx = px - q[0], dy = py - q[1], dz = pz - q[2];
      const float d =
          dx * dx + dy * dy + dz * dz;  // as L2_Simple_Adaptor: ((0 + dx^2) + dy^2) + dz^2
      if (!(d <= r2)) continue;
      const uint32_t i = index[j];
      if (n == k && !(d < d2[k - 1] || (d == d2[k - 1] && i < idx[k - 1]))) continue;
      size_t at = n < k ? n++ : k - 1;  // a full set drops its farthest
      for (; at > 0 && (d2[at - 1] > d || (d2[at - 1] == d && idx[at - 1] > i)); --at) {
        idx[at] = idx[at - 1], d2[at] = d2[at - 1];
      }
      idx[at] = i, d2[at] = d;
      if (n == k) bound = d2[k - 1] * kSlack;
    }
  }
  return n;
}

}  // namespace hv
