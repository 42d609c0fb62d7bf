// PCL MinCutSegmentation on plain arrays: see bench/pcl_mincut.h.
#include "bench/pcl_mincut.h"

#include <pcl/point_types.h>
#include <pcl/segmentation/min_cut_segmentation.h>

#include <chrono>

namespace hv::bench {

double pcl_min_cut(const PclCutInput& in, std::vector<int>* object) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : in.points) cloud->push_back(pcl::PointXYZ(p[0], p[1], p[2]));
  pcl::PointCloud<pcl::PointXYZ>::Ptr fg(new pcl::PointCloud<pcl::PointXYZ>),
      bg(new pcl::PointCloud<pcl::PointXYZ>);
  for (int i : in.object) fg->push_back((*cloud)[i]);
  for (int i : in.background) bg->push_back((*cloud)[i]);
  const auto t0 = std::chrono::steady_clock::now();
  pcl::MinCutSegmentation<pcl::PointXYZ> seg;
  seg.setInputCloud(cloud);
  seg.setForegroundPoints(fg);
  seg.setBackgroundPoints(bg);
  seg.setSigma(in.sigma);
  seg.setRadius(in.radius);
  seg.setNumberOfNeighbours(in.neighbours);
  seg.setSourceWeight(in.source_weight);
  std::vector<pcl::PointIndices> clusters;
  seg.extract(clusters);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  object->clear();
  if (clusters.size() > 1) object->assign(clusters[1].indices.begin(), clusters[1].indices.end());
  return s;
}

}  // namespace hv::bench
