#pragma once
// A uniform grid over 3D points for the k nearest neighbours within a radius: the graph
// cut's intra- and inter-frame arcs (paper Sect. 4.2). A bounded query needs only the
// cells within `reach` of the query's own, so it tests a short list of candidates
// instead of descending a tree; and every query of one cell shares that list, found once.
// Answers are exact (the same points as a brute-force scan), nearest first, equal
// distances by lower index. Thread-safety: a built grid may be read concurrently.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hv {

class NeighbourGrid {
 public:
  // Cell coordinates, one a point: floor(x / side) clamped to +-2^20 (far points share the
  // edge cells, which keeps the answers exact).
  struct Cell {
    int32_t x, y, z;
  };

  NeighbourGrid() = default;
  // n points, point i's xyz floats at `xyz + i * stride_bytes`; cubic cells of `side`
  // (> 0). A query of radius r needs reach >= r / side; grids that answer each other's
  // queries (a frame's and the next's) must share the side.
  NeighbourGrid(const float* xyz, size_t stride_bytes, size_t n, double side);

  size_t size() const { return index_.size(); }
  size_t cells() const { return cell_begin_.empty() ? 0 : cell_begin_.size() - 1; }
  // Cell c holds the points at grid positions [cell_begin(c), cell_begin(c + 1)); the grid
  // position k is point(k) of the constructor's order. Queries in grid order visit the same
  // cells one after another.
  size_t cell_begin(size_t c) const { return cell_begin_[c]; }
  uint32_t point(size_t k) const { return index_[k]; }
  Cell cell(size_t c) const;
  const float* position(size_t k) const { return &xyz_[3 * k]; }

  // The points of this grid in the cells at most `reach` from a cell along each axis: the
  // candidates of every query in that cell of a grid of the same side whose radius is at
  // most reach * side. They are runs of the grid's positions, one a row of cells, not
  // copies; gathering cells of one row in increasing x (grid order) moves each run's ends
  // instead of looking the rows up again.
  class Candidates {
   public:
    size_t size() const;
    // The k nearest candidates at squared distance <= r2 of p, a point in the cell
    // gathered, into idx / d2 (room for k each, the constructor's point numbers); returns
    // how many. Distances are summed as nanoflann's L2_Simple_Adaptor sums them, so the
    // two agree to the bit.
    size_t knn_within(const float* p, size_t k, float r2, uint32_t* idx, float* d2) const;

   private:
    friend class NeighbourGrid;
    struct Run {
      uint32_t row;
      int32_t dy, dz;   // the row's offset from the cell gathered
      uint32_t lo, hi;  // its cells [lo, hi) within reach along x
    };
    const NeighbourGrid* grid_ = nullptr;
    int reach_ = -1;
    Cell at_{};
    std::vector<Run> runs_;
  };
  void gather(Cell c, int reach, Candidates* out) const;

  // Bytes a point a grid holds at most (a cell and a row of its own, the row table at a
  // quarter full), and more while it is built (the sort), for budgets.
  static constexpr size_t kBytesPerPoint = 3 * sizeof(float) + sizeof(uint32_t) +
                                           2 * sizeof(uint32_t) + sizeof(uint64_t) +
                                           sizeof(uint32_t) + 4 * sizeof(uint32_t);
  static constexpr size_t kBuildBytesPerPoint = 16;

 private:
  size_t find_row(uint64_t key) const;

  double side_ = 1;
  std::vector<float> xyz_;            // positions in grid order
  std::vector<uint32_t> index_;       // grid position -> point number
  std::vector<uint32_t> cell_begin_;  // per cell, then the end
  std::vector<int32_t> cell_x_;       // per cell
  std::vector<uint64_t> row_key_;     // per row of cells (y, z), rows in (z, y) order
  std::vector<uint32_t> row_begin_;   // per row, its first cell; then the cell count
  std::vector<uint32_t> slots_;       // open-addressing table of rows (row + 1; 0 empty)
  uint64_t mask_ = 0;
};

}  // namespace hv
