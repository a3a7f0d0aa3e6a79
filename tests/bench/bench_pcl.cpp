// sylva-bench-requires: pcl
// bench_pcl: the Point Cloud Library (Debian libpcl-dev, PCL 1.13) as a peer of three
// sylva benchmarks, on the very files those benchmarks write, so the numbers sit in
// one table with theirs:
//
//   bench_pcl pmf FILE.las [--repeat R] [--exact-points N]
//       ground filtering of bench_filter's cloud: pcl::ApproximateProgressiveMorphologicalFilter
//       on all points and the exact pcl::ProgressiveMorphologicalFilter on the first N
//       (default 100000; it is O(n · window) per level); errors against the simulator's
//       truth (extra-bytes field truth_class, 1 = ground). Rows as bench_filter's.
//   bench_pcl features POINTS.bin [K] [--repeat R]
//       k-NN covariance + eigen analysis per point (pcl::NormalEstimation, 1 thread, and
//       NormalEstimationOMP, 2 threads: normal + surface variation λ3/Σλ — the part of the
//       eigenfeatures PCL offers) on bench_features' float64 xyz file; KdTreeFLANN build
//       included. Prints wall and CPU seconds.
//   bench_pcl registration DIR [--repeat R]
//       pcl::GeneralizedIterativeClosestPoint (k = 20 covariances, 1 m correspondence
//       gate, --max-iterations 64, --optimizer-iterations 20) and point-to-plane ICP on bench_registration's pair from its
//       initial pose; rows `RESULT pcl 1 method time_s iterations planimetric_m altimetric_m`
//       as bench_registration_peers.py prints them.
//
// Only PCL's public API is called here; parameters follow PCL's documentation.
#include "sylva/core/point_cloud.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/io.hpp"
#include "bench/bench_timing.hpp"

#include <pcl/features/normal_3d.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>
#include <pcl/segmentation/approximate_progressive_morphological_filter.h>
#include <pcl/segmentation/progressive_morphological_filter.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

using namespace sylva;

namespace {

using bench::best_of;
using bench::Timing;

int option(int argc, char** argv, const char* name, int def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) return std::atoi(argv[i + 1]);
  return def;
}

// World coordinates minus `shift` as PCL's float points.
pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const PointCloud& c, const Eigen::Vector3d& shift) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr p(new pcl::PointCloud<pcl::PointXYZ>);
  p->resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d q = c.world(i) - shift;
    (*p)[i] = pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
  }
  return p;
}

void filter_row(const char* name, const Timing& t, const std::vector<std::uint8_t>& truth, const std::vector<int>& ground_idx,
                std::size_t n) {
  std::vector<std::uint8_t> g(n, 0);
  for (int i : ground_idx) g[static_cast<std::size_t>(i)] = 1;
  std::size_t tg = 0, t1 = 0, t2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    tg += truth[i];
    t1 += truth[i] && !g[i];
    t2 += !truth[i] && g[i];
  }
  std::printf("%-34s %9.3f %9.3f %12.0f %8.2f %8.2f %8.2f\n", name, t.wall, t.cpu, static_cast<double>(n) / t.wall,
              100.0 * t1 / std::max<std::size_t>(1, tg), 100.0 * t2 / std::max<std::size_t>(1, n - tg), 100.0 * (t1 + t2) / n);
}

// Parameters of PCL's ground-filter tutorial scaled to a forest: windows up to 16 m
// (larger than a crown), slope 1, initial distance 0.5 m, maximum 3 m, 1 m cells.
template <class Filter>
void pmf_parameters(Filter& f, const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud) {
  f.setInputCloud(cloud);
  f.setMaxWindowSize(16);
  f.setSlope(1.0f);
  f.setInitialDistance(0.5f);
  f.setMaxDistance(3.0f);
  f.setCellSize(1.0f);
  f.setBase(2.0f);
  f.setExponential(true);
}

int run_pmf(int argc, char** argv) {
  const PointCloud c = io::read(argv[2]);
  const int repeat = option(argc, argv, "--repeat", 3);
  const auto* tc = c.attribute("truth_class");
  if (!tc) {
    std::fprintf(stderr, "bench_pcl: %s has no truth_class field\n", argv[2]);
    return 1;
  }
  std::vector<std::uint8_t> truth(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) truth[i] = tc->as_double(i) == 1.0;
  Eigen::Vector3d lo = c.world(0);
  for (std::size_t i = 1; i < c.size(); ++i) lo = lo.cwiseMin(c.world(i));
  const auto cloud = to_pcl(c, lo);
  std::vector<int> ground;
  const Timing ta = best_of(repeat, [&] {
    pcl::ApproximateProgressiveMorphologicalFilter<pcl::PointXYZ> f;
    pmf_parameters(f, cloud);
    f.setNumberOfThreads(1);
    ground.clear();
    f.extract(ground);
  });
  filter_row("PCL approximate PMF (1 thread)", ta, truth, ground, c.size());
  const std::size_t ne = std::min<std::size_t>(c.size(), static_cast<std::size_t>(option(argc, argv, "--exact-points", 100000)));
  pcl::PointCloud<pcl::PointXYZ>::Ptr sub(new pcl::PointCloud<pcl::PointXYZ>);
  sub->insert(sub->end(), cloud->begin(), cloud->begin() + static_cast<long>(ne));
  std::vector<std::uint8_t> sub_truth(truth.begin(), truth.begin() + static_cast<long>(ne));
  const Timing te = best_of(1, [&] {
    pcl::ProgressiveMorphologicalFilter<pcl::PointXYZ> f;
    pmf_parameters(f, sub);
    ground.clear();
    f.extract(ground);
  });
  const std::string name = "PCL exact PMF, first " + std::to_string(ne) + " pts";
  filter_row(name.c_str(), te, sub_truth, ground, ne);
  return 0;
}

int run_features(int argc, char** argv) {
  std::ifstream in(argv[2], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "bench_pcl: cannot open %s\n", argv[2]);
    return 1;
  }
  in.seekg(0, std::ios::end);
  const std::size_t n = static_cast<std::size_t>(in.tellg()) / 24;
  in.seekg(0);
  std::vector<double> xyz(3 * n, 0.0);
  in.read(reinterpret_cast<char*>(xyz.data()), static_cast<std::streamsize>(24 * n));
  const int k = argc > 3 && argv[3][0] != '-' ? std::atoi(argv[3]) : 20;
  const int repeat = option(argc, argv, "--repeat", 3);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(n);
  for (std::size_t i = 0; i < n; ++i)
    (*cloud)[i] = pcl::PointXYZ(static_cast<float>(xyz[3 * i]), static_cast<float>(xyz[3 * i + 1]), static_cast<float>(xyz[3 * i + 2]));
  double check = 0;
  for (int threads : {1, 2}) {
    const Timing t = best_of(repeat, [&] {
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      pcl::PointCloud<pcl::Normal> normals;
      if (threads == 1) {
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
        ne.setInputCloud(cloud);
        ne.setSearchMethod(tree);
        ne.setKSearch(k);
        ne.compute(normals);
      } else {
        pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(threads));
        ne.setInputCloud(cloud);
        ne.setSearchMethod(tree);
        ne.setKSearch(k);
        ne.compute(normals);
      }
      check = 0;
      for (const auto& q : normals) check += std::isfinite(q.curvature) ? q.curvature : 0.0;
      check /= static_cast<double>(normals.size());
    });
    std::printf("RESULT pcl_normals %d threads: %zu points k=%d wall %.3f s cpu %.3f s mean_surface_variation %.6f\n", threads, n, k,
                t.wall, t.cpu, check);
  }
  return 0;
}

int run_registration(int argc, char** argv) {
  const std::string dir = argv[2];
  const int repeat = option(argc, argv, "--repeat", 3);
  const PointCloud src = io::read(dir + "/bench_source.ply"), tgt = io::read(dir + "/bench_target.ply");
  // PCL works in float: each cloud is centred on its own mean (the source may lie in a
  // far-away frame), and the transforms are expressed between the two centred frames.
  auto mean_of = [](const PointCloud& pc) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < pc.size(); ++i) m += pc.world(i);
    return (m / static_cast<double>(pc.size())).eval();
  };
  const Eigen::Vector3d cs = mean_of(src), c = mean_of(tgt);
  auto shifted = [&](const Eigen::Isometry3d& T) {  // translate(-c) * T * translate(cs)
    Eigen::Isometry3d S = Eigen::Isometry3d::Identity(), Si = Eigen::Isometry3d::Identity();
    S.translation() = -c;
    Si.translation() = cs;
    return S * T * Si;
  };
  const Eigen::Isometry3d T0 = shifted(graph::read_transform(dir + "/bench_init.txt"));
  const Eigen::Isometry3d Tref = shifted(graph::read_transform(dir + "/bench_reference.txt"));
  const auto s = to_pcl(src, cs), t = to_pcl(tgt, c);
  auto accuracy = [&](const Eigen::Matrix4d& T, double& planim, double& altim) {
    double sp = 0, sa = 0;
    for (std::size_t i = 0; i < src.size(); ++i) {
      const Eigen::Vector3d p = src.world(i) - cs;
      const Eigen::Vector3d d = (T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>()) - (Tref * p);
      sp += d.head<2>().squaredNorm();
      sa += d.z() * d.z();
    }
    planim = std::sqrt(sp / static_cast<double>(src.size()));
    altim = std::sqrt(sa / static_cast<double>(src.size()));
  };
  // --from-reference: start at the reference pose (a check of this driver: PCL must stay there)
  bool from_ref = false;
  for (int i = 1; i < argc; ++i) from_ref = from_ref || std::string(argv[i]) == "--from-reference";
  const Eigen::Matrix4f guess = (from_ref ? Tref : T0).matrix().cast<float>();
  const int max_it = option(argc, argv, "--max-iterations", 64), opt_it = option(argc, argv, "--optimizer-iterations", 20);
  for (const std::string method : {"point_to_plane", "plane_to_plane"}) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    int iterations = -1;
    const Timing tm = best_of(repeat, [&] {
      pcl::PointCloud<pcl::PointXYZ> aligned;
      if (method == "plane_to_plane") {
        pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> g;
        g.setInputSource(s);
        g.setInputTarget(t);
        g.setCorrespondenceRandomness(20);  // k of the covariances
        g.setMaxCorrespondenceDistance(1.0);
        g.setMaximumIterations(max_it);
        g.setMaximumOptimizerIterations(opt_it);
        g.setTransformationEpsilon(1e-10);
        g.setRotationEpsilon(1e-10);
        g.setEuclideanFitnessEpsilon(-1.0);  // stop on the transformation only
        g.align(aligned, guess);
        T = g.getFinalTransformation().cast<double>();
      } else {
        using PN = pcl::PointNormal;
        auto with_normals = [&](const pcl::PointCloud<pcl::PointXYZ>::Ptr& in) {
          pcl::PointCloud<pcl::Normal> nn;
          pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
          ne.setInputCloud(in);
          ne.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
          ne.setKSearch(20);
          ne.compute(nn);
          pcl::PointCloud<PN>::Ptr out(new pcl::PointCloud<PN>);
          pcl::concatenateFields(*in, nn, *out);
          return out;
        };
        const auto sn = with_normals(s), tn = with_normals(t);
        pcl::IterativeClosestPoint<PN, PN> icp;
        icp.setTransformationEstimation(
            pcl::registration::TransformationEstimationPointToPlaneLLS<PN, PN>::Ptr(new pcl::registration::TransformationEstimationPointToPlaneLLS<PN, PN>));
        icp.setInputSource(sn);
        icp.setInputTarget(tn);
        icp.setMaxCorrespondenceDistance(1.0);
        icp.setMaximumIterations(max_it);
        icp.setTransformationEpsilon(1e-10);
        icp.setEuclideanFitnessEpsilon(-1.0);
        pcl::PointCloud<PN> al;
        icp.align(al, guess);
        T = icp.getFinalTransformation().cast<double>();
      }
    });
    double planim = 0, altim = 0;
    accuracy(T, planim, altim);
    std::printf("RESULT pcl 1 %s %.4f %d %.4f %.4f   (cpu %.3f s)\n", method.c_str(), tm.wall, iterations, planim, altim, tm.cpu);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 2 ? argv[1] : "";
  try {
    if (mode == "pmf") return run_pmf(argc, argv);
    if (mode == "features") return run_features(argc, argv);
    if (mode == "registration") return run_registration(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pcl: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: bench_pcl pmf FILE.las | features POINTS.bin [K] | registration DIR  [--repeat R]\n");
  return 2;
}
