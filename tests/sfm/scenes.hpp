#pragma once
// Synthetic scenes with known truth for the sfm tests.
#include "sylva/sfm/pose.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace sfm_test {

inline Eigen::Matrix3d random_rotation(std::mt19937_64& rng, double max_angle_rad) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-max_angle_rad, max_angle_rad);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  return Eigen::AngleAxisd(u(rng), axis).toRotationMatrix();
}

/// Two calibrated views: camera 1 at the origin (identity), camera 2 = [R | t],
/// points in front of both; observations in normalised coordinates.
struct TwoViewScene {
  Eigen::Matrix3d R;  // p2 = R p1 + t
  Eigen::Vector3d t;
  std::vector<Eigen::Vector3d> X;  // camera-1 frame
  std::vector<Eigen::Vector2d> x1, x2;
};

inline TwoViewScene make_two_view(std::mt19937_64& rng, int n, bool planar = false, bool pure_rotation = false) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(4.0, 12.0);
  TwoViewScene s;
  s.R = random_rotation(rng, 0.3);
  s.t = pure_rotation ? Eigen::Vector3d::Zero() : Eigen::Vector3d(u(rng) + 2.0, 0.5 * u(rng), 0.3 * u(rng));
  const Eigen::Vector3d nrm = Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 1.0).normalized();
  while (static_cast<int>(s.X.size()) < n) {
    Eigen::Vector3d X;
    if (planar) {
      // plane nrm·X = 8 through the field of view
      const Eigen::Vector2d xy(0.6 * u(rng), 0.6 * u(rng));
      const Eigen::Vector3d ray(xy.x(), xy.y(), 1.0);
      X = ray * (8.0 / nrm.dot(ray));
    } else {
      const double z = depth(rng);
      X = Eigen::Vector3d(0.6 * u(rng) * z, 0.6 * u(rng) * z, z);
    }
    const Eigen::Vector3d X2 = s.R * X + s.t;
    if (X2.z() < 1.0) continue;
    s.X.push_back(X);
    s.x1.push_back(X.head<2>() / X.z());
    s.x2.push_back(X2.head<2>() / X2.z());
  }
  return s;
}

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Distance between two matrices up to scale and sign (both normalised to unit norm).
inline double up_to_scale(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d a = A / A.norm(), b = B / B.norm();
  return std::min((a - b).norm(), (a + b).norm());
}

inline Eigen::Matrix3d K_matrix(double f, double cx, double cy) {
  Eigen::Matrix3d K;
  K << f, 0, cx, 0, f, cy, 0, 0, 1;
  return K;
}
inline Eigen::Vector2d to_pixel(const Eigen::Matrix3d& K, const Eigen::Vector2d& xn) {
  return (K * Eigen::Vector3d(xn.x(), xn.y(), 1.0)).head<2>();
}

}  // namespace sfm_test
