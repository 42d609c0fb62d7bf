#pragma once
// Draco as a peer codec for tile blocks (bench only): positions, colours (and normals) of
// a tile as a Draco point cloud at a given position quantisation.
#include <cstddef>
#include <vector>

#include "store/model/hypersurfel.h"

namespace hv::bench {

struct DracoResult {
  size_t bytes = 0;           // kd-tree encoding (smallest; reorders points)
  double max_pos_error = 0;   // measured with the order-preserving sequential encoding
  double encode_seconds = 0;  // kd-tree encode time
  double decode_seconds = 0;  // kd-tree decode time
};

// normal_bits == 0: no normal attribute.
DracoResult draco_encode(const std::vector<Hypersurfel>& surfels, int position_bits,
                         int normal_bits);

}  // namespace hv::bench
