#pragma once
// A K-component Gaussian mixture over RGB colours, fitted by k-means then EM (internal to
// ops/; used by the graph cut's data term, paper Sect. 4.4).
#include <Eigen/Core>
#include <vector>

namespace hv {

class ColourGmm {
 public:
  // Deterministic: seeded by farthest-point sampling from the first colour.
  void fit(const std::vector<Eigen::Vector3d>& colours, int components, int iterations = 10);
  // Eq. (5): D = -log sum_k w_k exp(-1/2 (c - mu_k)^T Sigma_k^-1 (c - mu_k)).
  double neg_log_likelihood(const Eigen::Vector3d& c) const;

 private:
  std::vector<double> w_;
  std::vector<Eigen::Vector3d> mu_;
  std::vector<Eigen::Matrix3d> inv_;
};

}  // namespace hv
