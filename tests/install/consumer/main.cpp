// A user's program built against the installed sylva package.
#include <sylva/sylva.hpp>

#include <cstdio>
#include <vector>

int main() {
  const std::vector<Eigen::Vector3d> pts{{0, 0, 0}, {2, 4, 6}};
  const sylva::Box3d box = sylva::bounding_box(pts);
  const Eigen::Vector3d c = box.center();
  std::printf("centroid %g %g %g\n", c.x(), c.y(), c.z());
  return 0;
}
