#pragma once
// 3D outputs of a slice: binary PLY (Blender, CloudCompare, MeshLab), Draco .drc and
// OpenVDB points .vdb (Houdini). Each carries positions p', normals and colours; PLY and
// VDB also the label and time. Writes are atomic (temp + rename).

#include <string>
#include <vector>

#include "ops/slice.h"
#include "store/base/status.h"

namespace hv {

class Env;

// env: where the finished file is published (null: the POSIX Env).
Status write_ply(const std::vector<SliceSample>& samples, const std::string& path,
                 Env* env = nullptr);
// position_bits: Draco position quantisation (normals use 10 bits).
Status write_draco(const std::vector<SliceSample>& samples, const std::string& path,
                   int position_bits = 16, Env* env = nullptr);
Status write_vdb_points(const std::vector<SliceSample>& samples, const std::string& path,
                        Env* env = nullptr);

}  // namespace hv
