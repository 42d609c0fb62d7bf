// Open3D's RGB-D chain and kd-tree for hv_bench; see bench/open3d_peer.h.
#include "bench/open3d_peer.h"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/io/ImageIO.h>
#include <open3d/io/PointCloudIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>

namespace hv::bench {

using Clock = std::chrono::steady_clock;

Open3dChain open3d_rgbd_chain(const std::vector<Open3dFrame>& frames, double depth_scale,
                              double depth_trunc, const std::string& out_dir) {
  Open3dChain out;
  const auto t0 = Clock::now();
  for (size_t i = 0; i < frames.size(); ++i) {
    const Open3dFrame& f = frames[i];
    open3d::geometry::Image colour, depth;
    open3d::io::ReadImage(f.colour, colour);
    open3d::io::ReadImage(f.depth, depth);
    auto rgbd = open3d::geometry::RGBDImage::CreateFromColorAndDepth(colour, depth, depth_scale,
                                                                     depth_trunc, false);
    Eigen::Matrix3d K;
    K << f.K[0], f.K[1], f.K[2], f.K[3], f.K[4], f.K[5], f.K[6], f.K[7], f.K[8];
    const open3d::camera::PinholeCameraIntrinsic intrinsic(f.width, f.height, K);
    Eigen::Matrix4d extrinsic;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) extrinsic(r, c) = f.world_to_camera[r * 4 + c];
    }
    auto cloud = open3d::geometry::PointCloud::CreateFromRGBDImage(*rgbd, intrinsic, extrinsic);
    cloud->EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(9));
    open3d::io::WritePointCloud(out_dir + "/frame-" + std::to_string(i) + ".ply", *cloud);
    out.points += cloud->points_.size();
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

double open3d_knn_seconds(const std::vector<std::array<float, 3>>& points, int k, int threads) {
  Eigen::MatrixXd data(3, points.size());
  for (size_t i = 0; i < points.size(); ++i)
    data.col(i) = Eigen::Vector3d(points[i][0], points[i][1], points[i][2]);
  const open3d::geometry::KDTreeFlann tree(data);
  const auto t0 = Clock::now();
  tbb::task_arena(threads).execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096),
                      [&](const tbb::blocked_range<size_t>& r) {
                        std::vector<int> idx;
                        std::vector<double> d2;
                        for (size_t i = r.begin(); i != r.end(); ++i)
                          tree.SearchKNN(Eigen::Vector3d(data.col(i)), k, idx, d2);
                      });
  });
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace hv::bench
