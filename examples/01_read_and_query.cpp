// Lesson 1: read a point cloud, build a k-d tree, ask it for neighbours.
//
// Problem: almost every method in this library — eigenfeatures, outlier removal,
// cloud-to-cloud distances, ICP — starts with "which points are near this one?".
// Scanning all N points for each of N queries costs O(N²); a k-d tree (Friedman,
// Bentley & Finkel 1977) answers a k-nearest query in about O(log N + k).
//
// Method: sylva::io::read picks the format (LAS, PLY, XYZ) from the magic bytes.
// The cloud keeps double positions relative to origin() — UTM northings of 7e6 m
// stay exact — and sylva::spatial::KdTree indexes those small local coordinates.
// We ask for the k = 8 nearest points of the first point and for all points within
// r = 1 m, then check the first answer by brute force.
//
// Run: example_01_read_and_query [cloud.las|.ply|.xyz]
//      (default: ../shared/data/lidartree_chablais3/las_chablais3.las, 92k ALS points)
#include "sylva/io/io.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace sylva;
  const std::string path = argc > 1 ? argv[1] : std::string(SYLVA_EXAMPLE_DATA "/lidartree_chablais3/las_chablais3.las");
  try {
    const PointCloud cloud = io::read(path);
    std::printf("%s: %zu points, origin (%.3f, %.3f, %.3f)\n", path.c_str(), cloud.size(), cloud.origin().x(),
                cloud.origin().y(), cloud.origin().z());
    if (cloud.empty()) return 0;

    const spatial::KdTree<PointCloud> tree(cloud);  // the cloud must outlive the tree
    const Eigen::Vector3d q = cloud.local(0);       // local coordinates (relative to origin)
    const auto nn = tree.knn(q, 8);
    std::printf("8 nearest of point 0 (world %.3f %.3f %.3f):\n", cloud.world(0).x(), cloud.world(0).y(),
                cloud.world(0).z());
    for (std::size_t j = 0; j < nn.size(); ++j)
      std::printf("  #%u at %.3f m\n", nn.indices[j], std::sqrt(static_cast<double>(nn.sq_dists[j])));

    const auto ball = tree.radius(q, 1.0);
    std::printf("points within 1 m: %zu\n", ball.size());

    // Check by brute force: the 8th smallest distance over all points.
    std::vector<double> d(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) d[i] = (cloud.local(i) - q).norm();
    std::nth_element(d.begin(), d.begin() + 7, d.end());
    std::printf("brute force 8th distance: %.3f m (tree: %.3f m)\n", d[7],
                std::sqrt(static_cast<double>(nn.sq_dists.back())));
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
