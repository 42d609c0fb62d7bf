#include "ops/src/gmm.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace hv {

void ColourGmm::fit(const std::vector<Eigen::Vector3d>& c, int k, int iterations) {
  const size_t n = c.size();
  k = std::max(1, std::min<int>(k, static_cast<int>(n)));
  // Farthest-point seeds.
  mu_.assign(1, c[0]);
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  while (static_cast<int>(mu_.size()) < k) {
    size_t best = 0;
    for (size_t i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], (c[i] - mu_.back()).squaredNorm());
      if (d2[i] > d2[best]) best = i;
    }
    mu_.push_back(c[best]);
  }
  // k-means for the start, then EM with full covariances.
  std::vector<int> assign(n, 0);
  for (int it = 0; it < 5; ++it) {
    std::vector<Eigen::Vector3d> sum(k, Eigen::Vector3d::Zero());
    std::vector<int> cnt(k, 0);
    for (size_t i = 0; i < n; ++i) {
      int b = 0;
      for (int j = 1; j < k; ++j) {
        if ((c[i] - mu_[j]).squaredNorm() < (c[i] - mu_[b]).squaredNorm()) b = j;
      }
      assign[i] = b;
      sum[b] += c[i];
      ++cnt[b];
    }
    for (int j = 0; j < k; ++j) {
      if (cnt[j]) mu_[j] = sum[j] / cnt[j];
    }
  }
  std::vector<Eigen::Matrix3d> cov(k, Eigen::Matrix3d::Identity() * 1e-3);
  w_.assign(k, 1.0 / k);
  std::vector<double> resp(n * k, 0.0);
  for (size_t i = 0; i < n; ++i) resp[i * k + assign[i]] = 1.0;
  for (int it = 0; it <= iterations; ++it) {
    // M step.
    for (int j = 0; j < k; ++j) {
      double r = 0;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < n; ++i) {
        r += resp[i * k + j];
        m += resp[i * k + j] * c[i];
      }
      if (r < 1e-9) continue;
      m /= r;
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      for (size_t i = 0; i < n; ++i) s += resp[i * k + j] * (c[i] - m) * (c[i] - m).transpose();
      mu_[j] = m;
      cov[j] = s / r + Eigen::Matrix3d::Identity() * 1e-4;  // regularised: 0.01 in colour units
      w_[j] = r / n;
    }
    if (it == iterations) break;
    // E step (with the normalising factor, as an EM for a mixture must).
    std::vector<Eigen::Matrix3d> inv(k);
    std::vector<double> norm(k);
    for (int j = 0; j < k; ++j) {
      inv[j] = cov[j].inverse();
      norm[j] = w_[j] / std::sqrt(cov[j].determinant());
    }
    for (size_t i = 0; i < n; ++i) {
      double total = 0;
      for (int j = 0; j < k; ++j) {
        const Eigen::Vector3d d = c[i] - mu_[j];
        const double p = norm[j] * std::exp(-0.5 * d.dot(inv[j] * d));
        resp[i * k + j] = p;
        total += p;
      }
      for (int j = 0; j < k; ++j) resp[i * k + j] = total > 0 ? resp[i * k + j] / total : 1.0 / k;
    }
  }
  inv_.resize(k);
  for (int j = 0; j < k; ++j) inv_[j] = cov[j].inverse();
}

double ColourGmm::neg_log_likelihood(const Eigen::Vector3d& c) const {
  double s = 0;
  for (size_t j = 0; j < w_.size(); ++j) {
    const Eigen::Vector3d d = c - mu_[j];
    s += w_[j] * std::exp(-0.5 * d.dot(inv_[j] * d));  // Eq. (5)
  }
  return -std::log(std::max(s, 1e-300));
}

}  // namespace hv
