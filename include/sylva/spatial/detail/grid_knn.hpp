#pragma once
/// @file grid_knn.hpp
/// @brief Internals of knn_all and features::compute_features: exact k nearest
///        neighbours of the points of a cloud among themselves (the query set is the
///        data set) with a uniform grid of cells.
///
/// The points are counting-sorted into the cells of a dense grid (cell edge h chosen
/// from the measured occupancy so that a non-empty cell holds about `target` points),
/// cells in (y, x, z) order with z fastest, coordinates stored as contiguous x, y, z
/// arrays in that order. knn_range (the fast path) takes the queries cell by cell: the
/// points of the 3×3×3 block of cells around the cell are gathered once, and each query
/// keeps every block point within a threshold (a guess from the previous query's k-th
/// distance, grown while fewer than k points pass, never above the query's distance to
/// the block's boundary; cells whose lower bound exceeds it are skipped), then the k
/// smallest of those. The block is kept per column (x, y offset): the cells of a
/// column within reach form one contiguous range. Distances are computed 4 (SSE2) or
/// 8 (AVX2, chosen at run time) at a time with the same float operations in the same
/// order as the scalar metric, so they are bit-identical; the passing points are
/// appended (AVX2: left-packed with one permutation), and the k smallest are placed by
/// their ranks (count of candidates strictly nearer, branch-free), with equal
/// distances (detected: the ranks are then no permutation) sorted by (distance, id).
/// A wider pass keeps the previous pass's candidates and distances. knn_slot (the general path) scans the query's own cell, then
/// rings of cells at Chebyshev distance 1, 2, ...; a cell is skipped when the lower
/// bound of its distance to the query exceeds the current k-th distance, and the search
/// stops when the next ring's lower bound does. Distances are (dx² + dy²) + dz² in Scalar from the
/// same packed coordinates and the list keeps the k smallest by (squared distance, id)
/// — exactly KdTree's metric and tie rule, so the answer equals the tree's (and the
/// brute force's). All bounds are made conservative by a relative margin far above
/// the rounding of the float distances, so no point that could enter the list is
/// skipped.
///
/// A query the grid cannot certify cheaply (more than `max_ring` rings needed, or a
/// point outside the grid's box, which is clipped to the 0.1–99.9 % quantiles when a
/// far outlier would make the dense grid too large) returns false; the caller then
/// asks the k-d tree, which gives the same exact answer.
///
/// Reference: Bentley, Stanat & Williams (1977) "The complexity of finding fixed-radius
/// near neighbors", Inf. Process. Lett. 6(6) (cell method); Cleary (1979) "Analysis of
/// an algorithm for finding nearest neighbors in Euclidean space", ACM TOMS 5(2).

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// AVX2 variants of the distance filter and the rank selection, chosen at run time
// (GCC/Clang on x86 built without -mavx2; the build's baseline is SSE2). Same float
// operations, no FMA: the distances are bit-identical to the SSE2 and scalar ones.
#if defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__)) && \
    !defined(SYLVA_NO_AVX2)
#define SYLVA_GRID_AVX2 1
#include <immintrin.h>
#endif

namespace sylva {
namespace spatial {
namespace detail {

template <class Scalar>
class GridKnn {
  static_assert(std::is_same<Scalar, float>::value, "GridKnn: float coordinates only");

public:
  /// @param xyz packed points x0,y0,z0,... (n of them)
  /// @param ids id of point j (tie rule and output), or nullptr for ids = j
  /// @param k the k the grid is tuned for (non-empty cells of about max(4, 0.8 k) points:
  ///        measured best for k = 20 on a forest cloud, 1 % of queries left to the tree)
  GridKnn(const Scalar* xyz, const std::uint32_t* ids, std::size_t n, std::size_t k, double occupancy = 0) : n_(n) {
    if (n < 64) return;  // not worth it: the tree answers
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) lo[d] = hi[d] = static_cast<double>(xyz[d]);
    for (std::size_t i = 1; i < n; ++i)
      for (int d = 0; d < 3; ++d) {
        const double v = static_cast<double>(xyz[3 * i + d]);
        lo[d] = v < lo[d] ? v : lo[d];
        hi[d] = v > hi[d] ? v : hi[d];
      }
    for (int d = 0; d < 3; ++d) hi_[d] = hi[d];
    const double target = occupancy > 0 ? occupancy : std::max(4.0, 0.8 * static_cast<double>(k));
    const double cap = 2.0 * static_cast<double>(n) + 4096.0;  // most cells of the dense grid
    std::vector<std::uint32_t> cell(n);
    auto cells_for = [&](double h) {
      double c = 1;
      for (int d = 0; d < 3; ++d) c *= std::floor((hi[d] - lo[d]) / h) + 1.0;
      return c;
    };
    double ext = 0;
    for (int d = 0; d < 3; ++d) ext = std::max(ext, hi[d] - lo[d]);
    if (!(ext > 0)) return;  // all points coincide
    // Start from the 3D-uniform guess, then correct by the measured occupancy of the
    // non-empty cells (surfaces and lines fill fewer cells than volumes).
    double vol = 1;
    for (int d = 0; d < 3; ++d) vol *= std::max(hi[d] - lo[d], 1e-3 * ext);
    double h = std::cbrt(vol * target / static_cast<double>(n));
    bool clipped = false;
    for (int iter = 0; iter < 4; ++iter) {
      if (cells_for(h) > cap && !clipped) {
        clip_quantiles(xyz, n, lo, hi);
        clipped = true;
        ext = 0;
        for (int d = 0; d < 3; ++d) ext = std::max(ext, hi[d] - lo[d]);
        if (!(ext > 0)) return;
      }
      while (cells_for(h) > cap) h *= 1.25;
      setup(lo, h);
      const double occ = static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(1, count_nonempty(xyz, cell)));
      if (occ > 0.6 * target && occ < 1.6 * target) break;
      h *= std::sqrt(target / occ);  // occupancy ~ h^2 on surfaces
    }
    while (cells_for(h) > cap) h *= 1.25;
    setup(lo, h);
    // counting sort into cells; points outside (clipped box) are left out
    const std::size_t cells = static_cast<std::size_t>(dim_[0]) * dim_[1] * dim_[2];
    start_.assign(cells + 1, 0);
    std::size_t inside = 0;
    for (std::size_t i = 0; i < n; ++i) {
      cell[i] = cell_of(xyz + 3 * i);
      if (cell[i] != outside) {
        ++start_[cell[i] + 1];
        ++inside;
      }
    }
    outside_ = n - inside;
    if (static_cast<double>(outside_) > 0.02 * static_cast<double>(n)) return;  // unusable
    for (std::size_t c = 1; c <= cells; ++c) start_[c] += start_[c - 1];
    x_.resize(inside);
    y_.resize(inside);
    z_.resize(inside);
    id_.resize(inside);
    pt_.resize(inside);
    slot_.assign(n, no_slot);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (cell[i] == outside) continue;
      const std::uint32_t s = fill[cell[i]]++;
      x_[s] = xyz[3 * i];
      y_[s] = xyz[3 * i + 1];
      z_[s] = xyz[3 * i + 2];
      id_[s] = ids ? ids[i] : static_cast<std::uint32_t>(i);
      pt_[s] = static_cast<std::uint32_t>(i);
      slot_[i] = s;
    }
    usable_ = true;
  }

  bool usable() const { return usable_; }
  /// Number of points in cells (slots), the rest are outside the grid.
  std::size_t slots() const { return x_.size(); }
  /// Packed index of the point in slot s.
  std::uint32_t point_of(std::size_t s) const { return pt_[s]; }
  /// Slot of packed point j, or no_slot when it lies outside the grid.
  std::uint32_t slot_of(std::size_t j) const { return slot_[j]; }
  static constexpr std::uint32_t no_slot = std::numeric_limits<std::uint32_t>::max();

  /// @brief The k nearest (by squared distance, then id) of the point in slot s, into
  ///        idx (ids) and d2, nearest first; `skip_self` leaves slot s itself out.
  /// @return false when the grid cannot certify the answer (the caller must ask the tree)
  bool knn_slot(std::size_t s, std::size_t k, bool skip_self, std::uint32_t* idx, Scalar* d2,
                Scalar guess = std::numeric_limits<Scalar>::infinity()) const {
    if (k == 0) return true;
    const Scalar q[3] = {x_[s], y_[s], z_[s]};
    double f[3];  // position in cell units
    int c[3];
    for (int d = 0; d < 3; ++d) {
      f[d] = (static_cast<double>(q[d]) - lo_[d]) * inv_h_;
      c[d] = std::min(dim_[d] - 1, std::max(0, static_cast<int>(f[d])));
    }
    const std::uint32_t self = skip_self ? static_cast<std::uint32_t>(s) : no_slot;
    std::vector<std::uint64_t>& buf = keys_buffer(1);
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    // Collects every point with squared distance <= thr. With at least k of them, the
    // k nearest are among them (exact for any thr); thr shrinks to the k-th distance
    // whenever the buffer grows past `cap`. A guess that proves too small (fewer than
    // k points within it) is retried without one.
    Scalar thr = guess >= Scalar(0) ? guess : inf;
    std::size_t count = 0;
    auto trim = [&]() {
      std::nth_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(k - 1), buf.begin() + static_cast<std::ptrdiff_t>(count));
      count = k;
      thr = from_bits(static_cast<std::uint32_t>(buf[k - 1] >> 32));
    };
    auto gap = [&](int d, int o) {
      double g = o > 0 ? (c[d] + o - f[d]) : o < 0 ? (f[d] - (c[d] + o + 1)) : 0.0;
      g = g * h_ - slack_;
      return g > 0 ? g * g : 0.0;
    };
    auto scan = [&](std::size_t a, std::size_t b) {
      if (buf.size() < count + (b - a)) buf.resize(2 * (count + (b - a)));
      std::uint64_t* out = buf.data() + count;
      const Scalar th = thr;
      for (std::size_t t = a; t < b; ++t) {
        const Scalar dx = q[0] - x_[t], dy = q[1] - y_[t], dz = q[2] - z_[t];
        const Scalar dd = dx * dx + dy * dy + dz * dz;
        *out = (std::uint64_t{bits(dd)} << 32) | id_[t];
        out += (dd <= th) & (t != self);
      }
      count = static_cast<std::size_t>(out - buf.data());
      const std::size_t cap = thr == inf ? k : 4 * k;
      if (count >= cap) trim();
    };
    auto visit = [&](int ox, int oy, int oz, double gxy) {
      const int cz = c[2] + oz;
      if (cz < 0 || cz >= dim_[2]) return;
      const double lb = gxy + gap(2, oz);
      if (lb * keep_ > static_cast<double>(thr)) return;
      const std::size_t kc = (static_cast<std::size_t>(c[1] + oy) * dim_[0] + (c[0] + ox)) * dim_[2] + cz;
      scan(start_[kc], start_[kc + 1]);
    };
    for (int attempt = 0; attempt < 2; ++attempt) {
      bool done = false, failed = false;
      for (int r = 0; !done; ++r) {
        // every cell at Chebyshev distance r (clipped to the grid)
        for (int oy = -r; oy <= r; ++oy) {
          const int cy = c[1] + oy;
          if (cy < 0 || cy >= dim_[1]) continue;
          const double gy = gap(1, oy);
          for (int ox = -r; ox <= r; ++ox) {
            const int cx = c[0] + ox;
            if (cx < 0 || cx >= dim_[0]) continue;
            const double gxy = gy + gap(0, ox);
            if (gxy * keep_ > static_cast<double>(thr)) continue;
            if (oy == -r || oy == r || ox == -r || ox == r) {
              for (int oz = -r; oz <= r; ++oz) visit(ox, oy, oz, gxy);
            } else {
              visit(ox, oy, -r, gxy);
              if (r > 0) visit(ox, oy, r, gxy);
            }
          }
        }
        // everything beyond ring r is at least this far (shrunk by the margin)
        double next = std::numeric_limits<double>::infinity();
        bool more = false;
        for (int d = 0; d < 3; ++d) {
          if (c[d] + r + 1 < dim_[d]) {
            more = true;
            next = std::min(next, (c[d] + r + 1 - f[d]) * h_ - slack_);
          }
          if (c[d] - r - 1 >= 0) {
            more = true;
            next = std::min(next, (f[d] - (c[d] - r)) * h_ - slack_);
          }
        }
        if (outside_ > 0) {  // points outside the grid's box lie beyond its faces
          more = true;
          for (int d = 0; d < 3; ++d) {
            next = std::min(next, f[d] * h_ - slack_);
            next = std::min(next, (dim_[d] - f[d]) * h_ - slack_);
          }
        }
        if (!more) {
          done = true;
        } else {
          const double nb = next > 0 ? next * next : 0.0;
          if (nb * keep_ > static_cast<double>(thr)) {
            done = true;
          } else if (r >= max_ring) {
            done = failed = true;
          }
        }
      }
      if (!failed && count >= k) {
        if (count > k) std::nth_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(k - 1), buf.begin() + static_cast<std::ptrdiff_t>(count));
        std::sort(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(k));
        for (std::size_t i = 0; i < k; ++i) {
          idx[i] = static_cast<std::uint32_t>(buf[i]);
          d2[i] = from_bits(static_cast<std::uint32_t>(buf[i] >> 32));
        }
        return true;
      }
      if (failed || thr == inf) return false;  // the tree answers
      thr = inf;  // the guess was too small: search again without it
      count = 0;
    }
    return false;
  }

  /// @brief The k nearest of the points in slots [b, e): row t − b of (idx, d2) for
///        slot t. Cell by cell: the points of the 3×3×3 block of cells around a cell
///        are gathered once, and each query of the cell takes the k smallest of its
///        distances to them, which is exact when its k-th distance does not exceed its
///        distance to the block's boundary. Queries where it does go to
///        `fallback(t, idx_row, d2_row)` (which must give the exact answer).
  template <class Fallback>
  void knn_range(std::size_t b, std::size_t e, std::size_t k, bool skip_self, std::uint32_t* idx, Scalar* d2,
                 Fallback&& fallback) const {
    if (b >= e || k == 0) return;
    const bool use_avx2 = avx2();
    (void)use_avx2;
    thread_local Block blk;
    thread_local std::vector<std::uint32_t> cand;
    std::vector<std::uint64_t>& buf = keys_buffer(0);
    if (buf.size() < 4 * k + 64) buf.resize(4 * k + 64);
    // cell of slot b
    std::size_t cell = static_cast<std::size_t>(std::upper_bound(start_.begin(), start_.end(), static_cast<std::uint32_t>(b)) - start_.begin()) - 1;
    // the first query starts from the last k-th distance of an earlier call (only a
    // guess: the answers never depend on it), later ones from the previous query's
    Scalar guess = last_kth_.load(std::memory_order_relaxed);
    // first threshold: alpha x the previous query's k-th squared distance, grown by
    // `grow` while fewer than k points lie within it (measured: 73 % need one pass)
    constexpr double alpha = 1.25;
    constexpr float grow = 1.3f;
    std::size_t t = b;
    while (t < e) {
      while (start_[cell + 1] <= t) ++cell;
      const std::size_t qe = std::min<std::size_t>(e, start_[cell + 1]);
      // cell coordinates (key = (cy * nx + cx) * nz + cz)
      const int cz = static_cast<int>(cell % static_cast<std::size_t>(dim_[2]));
      const std::size_t cxy = cell / static_cast<std::size_t>(dim_[2]);
      const int cx = static_cast<int>(cxy % static_cast<std::size_t>(dim_[0]));
      const int cy = static_cast<int>(cxy / static_cast<std::size_t>(dim_[0]));
      gather(cx, cy, cz, blk);
      const int c[3] = {cx, cy, cz};
      const std::size_t m = blk.x.size();
      if (buf.size() < m + 16) buf.resize(m + 16);
      std::uint64_t* keys = buf.data();
      if (cand.size() < 2 * (m + 16)) cand.resize(2 * (m + 16));
      std::uint32_t* cand_d = cand.data();  // squared distances (float bits) of the candidates
      std::uint32_t* cand_i = cand_d + (m + 16);  // their ids
      if (blk.d.size() < m) blk.d.resize(m);
      float* D = blk.d.data();  // the current query's distances to the segments computed so far
      const std::size_t ncol = blk.col.size();
      std::uint32_t cb[9], ce[9];  // per column, the block range whose distances are stored
      for (; t < qe; ++t) {
        const Scalar qx = x_[t], qy = y_[t], qz = z_[t];
        const std::uint32_t self = skip_self ? id_[t] : no_slot;
        // distance from the query to the block's boundary (cell units), per side
        double margin = std::numeric_limits<double>::infinity();
        const Scalar qq[3] = {qx, qy, qz};
        for (int d = 0; d < 3; ++d) {
          const double f = (static_cast<double>(qq[d]) - lo_[d]) * inv_h_;
          if (c[d] - 1 >= 0) margin = std::min(margin, f - (c[d] - 1));
          else if (outside_ > 0) margin = std::min(margin, f);
          if (c[d] + 1 < dim_[d]) margin = std::min(margin, (c[d] + 2) - f);
          else if (outside_ > 0) margin = std::min(margin, dim_[d] - f);
        }
        margin = margin * h_ - slack_;
        const double cert = margin > 0 ? margin * margin * keep_ : 0.0;  // certified up to this d²
        // squared lower bounds of the distance to the cells at offset -1, 0, +1 per axis
        double g[3][3];
        for (int d = 0; d < 3; ++d) {
          const double f = (static_cast<double>(qq[d]) - lo_[d]) * inv_h_;
          const double lo_gap = (f - c[d]) * h_ - slack_, hi_gap = (c[d] + 1 - f) * h_ - slack_;
          g[d][0] = lo_gap > 0 ? lo_gap * lo_gap * keep_ : 0.0;
          g[d][1] = 0.0;
          g[d][2] = hi_gap > 0 ? hi_gap * hi_gap * keep_ : 0.0;
        }
        const float* X = blk.x.data();
        const float* Y = blk.y.data();
        const float* Z = blk.z.data();
        const std::uint32_t* ID = blk.id.data();
        const Scalar certf = cert >= static_cast<double>(std::numeric_limits<Scalar>::max())
                                 ? std::numeric_limits<Scalar>::infinity()
                                 : static_cast<Scalar>(cert) > cert ? std::nextafter(static_cast<Scalar>(cert), Scalar(0))
                                                                    : static_cast<Scalar>(cert);
        std::uint32_t* ri = idx + (t - b) * k;
        Scalar* rd = d2 + (t - b) * k;
        bool ok = false;
        Scalar thr = std::min(guess, certf);
        // a pass that finds fewer than k points keeps them and the distances it
        // computed: the next (wider) pass adds the points in (lower, thr] and computes
        // only the segments it newly reaches
        Scalar lower = -1;
        std::size_t cnt = 0;
        for (std::size_t ci = 0; ci < ncol; ++ci) cb[ci] = ce[ci] = blk.col[ci].b[1];
        for (int pass = 0; pass < 6 && !ok; ++pass) {
          const double thr_d = static_cast<double>(thr);
          const Query qu{X, Y, Z, ID, D, cand_d, cand_i, qx, qy, qz, self};
#if defined(SYLVA_GRID_AVX2)
          if (use_avx2)
            cnt = pass_avx2(blk, g, thr_d, thr, lower, cb, ce, qu, cnt);
          else
#endif
            cnt = pass_body<false>(blk, g, thr_d, thr, lower, cb, ce, qu, cnt);
          if (cnt >= k) {
            select_k(cand_d, cand_i, cnt, k, keys, ri, rd);
            ok = true;
          } else if (thr >= certf) {
            break;  // fewer than k points certified: the fallback answers
          } else {
            lower = thr;
            thr = std::min(certf, thr * grow);
          }
        }
        if (!ok) fallback(t, ri, rd);
        guess = static_cast<Scalar>(alpha * static_cast<double>(rd[k - 1]));
      }
    }
    last_kth_.store(guess, std::memory_order_relaxed);
  }

private:
  static constexpr std::uint32_t outside = std::numeric_limits<std::uint32_t>::max();
  static constexpr int max_ring = 4;

  static std::uint32_t bits(float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, 4);
    return b;
  }
  static float from_bits(std::uint32_t b) {
    float v;
    std::memcpy(&v, &b, 4);
    return v;
  }
  struct Block {
    std::vector<float> x, y, z, d;
    std::vector<std::uint32_t> id;
    struct Col {  // one column (x, y offset from the centre cell) of the block
      std::uint32_t b[3], e[3];  // its cells at z offset -1, 0, +1 (empty when outside the grid)
      int ox, oy;
    };
    std::vector<Col> col;
  };
  /// The points of the cells (cx ± 1, cy ± 1, cz ± 1) clipped to the grid, in blk.
  void gather(int cx, int cy, int cz, Block& blk) const {
    blk.x.clear();
    blk.y.clear();
    blk.z.clear();
    blk.id.clear();
    blk.col.clear();
    const int z0 = std::max(0, cz - 1), z1 = std::min(dim_[2] - 1, cz + 1);
    for (int y = std::max(0, cy - 1); y <= std::min(dim_[1] - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(dim_[0] - 1, cx + 1); ++x) {
        const std::size_t col = (static_cast<std::size_t>(y) * dim_[0] + x) * dim_[2];
        const std::size_t a = start_[col + z0], e = start_[col + z1 + 1];
        blk.x.insert(blk.x.end(), x_.begin() + a, x_.begin() + e);
        blk.y.insert(blk.y.end(), y_.begin() + a, y_.begin() + e);
        blk.z.insert(blk.z.end(), z_.begin() + a, z_.begin() + e);
        blk.id.insert(blk.id.end(), id_.begin() + a, id_.begin() + e);
        const std::uint32_t pos0 = static_cast<std::uint32_t>(blk.x.size() - (e - a));
        typename Block::Col c;
        c.ox = x - cx;
        c.oy = y - cy;
        std::uint32_t pos = pos0;
        for (int oz = -1; oz <= 1; ++oz) {
          const int z = cz + oz;
          const std::uint32_t len = z < 0 || z >= dim_[2] ? 0 : start_[col + z + 1] - start_[col + z];
          c.b[oz + 1] = pos;
          c.e[oz + 1] = pos += len;
        }
        if (pos > pos0) blk.col.push_back(c);
      }
    // NaN padding: the vector loops may read up to 7 points past a segment's end
    for (int j = 0; j < 8; ++j) {
      blk.x.push_back(std::numeric_limits<float>::quiet_NaN());
      blk.y.push_back(std::numeric_limits<float>::quiet_NaN());
      blk.z.push_back(std::numeric_limits<float>::quiet_NaN());
      blk.id.push_back(0);
    }
  }
  /// Candidates of one query are kept as two parallel arrays: the bits of the float
  /// squared distance (non-negative floats order like their bit patterns, also as
  /// signed 32-bit integers) and the id.
  static constexpr std::size_t rank_max = 64;  // rank selection up to this many candidates

  /// Appends to (cd, ci)[cnt, ...) the block points i in [b, e) with squared distance
  /// (dx² + dy²) + dz² <= thr and ID[i] != self; returns the new count. Reads up to 3
  /// entries past e (the block is padded with NaN coordinates, which never pass).
  static std::size_t filter(const float* X, const float* Y, const float* Z, const std::uint32_t* ID, std::size_t b,
                            std::size_t e, float qx, float qy, float qz, float thr, std::uint32_t self, float* D,
                            std::uint32_t* cd, std::uint32_t* ci, std::size_t cnt) {
#if defined(__SSE2__)
    const __m128 vx = _mm_set1_ps(qx), vy = _mm_set1_ps(qy), vz = _mm_set1_ps(qz), vt = _mm_set1_ps(thr);
    for (std::size_t i = b; i < e; i += 4) {
      const __m128 dx = _mm_sub_ps(vx, _mm_loadu_ps(X + i));
      const __m128 dy = _mm_sub_ps(vy, _mm_loadu_ps(Y + i));
      const __m128 dz = _mm_sub_ps(vz, _mm_loadu_ps(Z + i));
      // same operations and order as the scalar (dx*dx + dy*dy) + dz*dz: identical bits
      const __m128 dd = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
      _mm_storeu_ps(D + i, dd);
      unsigned mask = static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(dd, vt)));
      if (e - i < 4) mask &= (1u << (e - i)) - 1u;
      if (mask) {  // ~6 % of the points pass: branch on the whole vector, not per point
        alignas(16) std::uint32_t db[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(db), _mm_castps_si128(dd));
        do {
          const unsigned j = static_cast<unsigned>(__builtin_ctz(mask));
          mask &= mask - 1u;
          const std::uint32_t id = ID[i + j];
          cd[cnt] = db[j];
          ci[cnt] = id;
          cnt += id != self;
        } while (mask);
      }
    }
#else
    for (std::size_t i = b; i < e; ++i) {  // branch-free compaction
      const float dx = qx - X[i], dy = qy - Y[i], dz = qz - Z[i];
      const float dd = dx * dx + dy * dy + dz * dz;
      D[i] = dd;
      cd[cnt] = bits(dd);
      ci[cnt] = ID[i];
      cnt += (dd <= thr) & (ID[i] != self);
    }
#endif
    return cnt;
  }

#if defined(SYLVA_GRID_AVX2)
  /// For each 8-bit mask, the positions of its set bits in increasing order, 4 bits
  /// each (a left-packing permutation for _mm256_permutevar8x32).
  static const std::uint32_t* pack_table() {
    static const auto table = [] {
      std::array<std::uint32_t, 256> t{};
      for (unsigned m = 0; m < 256; ++m) {
        unsigned n = 0;
        for (unsigned j = 0; j < 8; ++j)
          if (m & (1u << j)) t[m] |= j << (4 * n++);
      }
      return t;
    }();
    return table.data();
  }
  /// filter with 8 points at a time, branch-free: the passing lanes (distance and id)
  /// are left-packed with one permutation and stored at the end of the candidates
  /// (writes up to 8 entries past the new count; reads up to 7 past e).
  __attribute__((target("avx2,popcnt"))) static std::size_t filter_avx2(const float* X, const float* Y,
                                                                        const float* Z, const std::uint32_t* ID,
                                                                        std::size_t b, std::size_t e, float qx, float qy,
                                                                        float qz, float thr, std::uint32_t self,
                                                                        float* D, std::uint32_t* cd, std::uint32_t* ci,
                                                                        std::size_t cnt) {
    const std::uint32_t* table = pack_table();
    const __m256 vx = _mm256_set1_ps(qx), vy = _mm256_set1_ps(qy), vz = _mm256_set1_ps(qz), vt = _mm256_set1_ps(thr);
    const __m256i vself = _mm256_set1_epi32(static_cast<int>(self));
    const __m256i shifts = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28), nibble = _mm256_set1_epi32(15);
    for (std::size_t i = b; i < e; i += 8) {
      const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(X + i));
      const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(Y + i));
      const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(Z + i));
      const __m256 dd = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
      _mm256_storeu_ps(D + i, dd);
      const __m256i id = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ID + i));
      unsigned mask = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(dd, vt, _CMP_LE_OQ)));
      mask &= ~static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(id, vself))));
      if (e - i < 8) mask &= (1u << (e - i)) - 1u;
      const __m256i perm =
          _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32(static_cast<int>(table[mask])), shifts), nibble);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(cd + cnt), _mm256_permutevar8x32_epi32(_mm256_castps_si256(dd), perm));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(ci + cnt), _mm256_permutevar8x32_epi32(id, perm));
      cnt += static_cast<std::size_t>(_mm_popcnt_u32(mask));
    }
    return cnt;
  }
  /// ranks with 8 candidates at a time (rank has room for 8 V entries).
  template <int V>
  __attribute__((target("avx2"))) static void ranks_avx2(const std::uint32_t* cd, std::size_t n, std::uint32_t* rank) {
    const __m256i* H = reinterpret_cast<const __m256i*>(cd);
    __m256i acc[V];
    for (int v = 0; v < V; ++v) acc[v] = _mm256_setzero_si256();
    for (std::size_t j = 0; j < n; ++j) {
      const __m256i hj = _mm256_set1_epi32(static_cast<int>(cd[j]));
      for (int v = 0; v < V; ++v) acc[v] = _mm256_sub_epi32(acc[v], _mm256_cmpgt_epi32(_mm256_loadu_si256(H + v), hj));
    }
    for (int v = 0; v < V; ++v) _mm256_storeu_si256(reinterpret_cast<__m256i*>(rank) + v, acc[v]);
  }
#endif

public:
  /// Whether the AVX2 variants are used (the CPU has AVX2, unless set_avx2(false)).
  static bool avx2() { return avx2_flag().load(std::memory_order_relaxed); }
  /// Chooses the SSE2 (false) or, where the CPU has it, the AVX2 (true) variants; for
  /// tests and measurements (the answers are identical).
  static void set_avx2(bool on) { avx2_flag().store(on && cpu_has_avx2(), std::memory_order_relaxed); }

private:
  static bool cpu_has_avx2() {
#if defined(SYLVA_GRID_AVX2)
    __builtin_cpu_init();  // safe also before main (static initialisers)
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
#else
    return false;
#endif
  }
  static std::atomic<bool>& avx2_flag() {
    static std::atomic<bool> on{cpu_has_avx2()};
    return on;
  }
  static std::size_t filter_any(const float* X, const float* Y, const float* Z, const std::uint32_t* ID, std::size_t b,
                                std::size_t e, float qx, float qy, float qz, float thr, std::uint32_t self, float* D,
                                std::uint32_t* cd, std::uint32_t* ci, std::size_t cnt) {
#if defined(SYLVA_GRID_AVX2)
    if (avx2()) return filter_avx2(X, Y, Z, ID, b, e, qx, qy, qz, thr, self, D, cd, ci, cnt);
#endif
    return filter(X, Y, Z, ID, b, e, qx, qy, qz, thr, self, D, cd, ci, cnt);
  }

  /// One query's arrays and position for the pass kernels.
  struct Query {
    const float *X, *Y, *Z;
    const std::uint32_t* ID;
    float* D;
    std::uint32_t *cd, *ci;
    float qx, qy, qz;
    std::uint32_t self;
  };
  struct Block;
  /// One pass of a query over the block's columns with threshold thr: the cells of a
  /// column within reach are contiguous (the centre cell, z offset 0, is the nearest;
  /// those at -1 / +1 join when their bound passes); [cb, ce) per column is the range
  /// whose distances earlier passes computed (all > lower there). Returns the count.
  template <bool Avx2>
#if defined(SYLVA_GRID_AVX2)
  __attribute__((always_inline))
#endif
  static inline std::size_t pass_body(const Block& blk, const double (&g)[3][3], double thr_d, float thr, float lower,
                                      std::uint32_t* cb, std::uint32_t* ce, const Query& q, std::size_t cnt) {
    const std::size_t ncol = blk.col.size();
    for (std::size_t ci = 0; ci < ncol; ++ci) {
      const auto& c = blk.col[ci];
      const double lxy = g[0][c.ox + 1] + g[1][c.oy + 1];
      if (lxy > thr_d) continue;
      const std::uint32_t lo = lxy + g[2][0] <= thr_d ? c.b[0] : c.b[1];
      const std::uint32_t hi = lxy + g[2][2] <= thr_d ? c.e[2] : c.e[1];
      if (ce[ci] > cb[ci]) cnt = filter_stored(q.D, q.ID, cb[ci], ce[ci], lower, thr, q.self, q.cd, q.ci, cnt);
      if (lo < cb[ci]) cnt = filter_v<Avx2>(q, lo, cb[ci], thr, cnt);
      if (ce[ci] < hi) cnt = filter_v<Avx2>(q, ce[ci], hi, thr, cnt);
      cb[ci] = lo;
      ce[ci] = hi;
    }
    return cnt;
  }
  template <bool Avx2>
#if defined(SYLVA_GRID_AVX2)
  __attribute__((always_inline))
#endif
  static inline std::size_t filter_v(const Query& q, std::size_t b, std::size_t e, float thr, std::size_t cnt) {
#if defined(SYLVA_GRID_AVX2)
    if (Avx2) return filter_avx2(q.X, q.Y, q.Z, q.ID, b, e, q.qx, q.qy, q.qz, thr, q.self, q.D, q.cd, q.ci, cnt);
#endif
    return filter(q.X, q.Y, q.Z, q.ID, b, e, q.qx, q.qy, q.qz, thr, q.self, q.D, q.cd, q.ci, cnt);
  }
#if defined(SYLVA_GRID_AVX2)
  __attribute__((target("avx2,popcnt"))) static std::size_t pass_avx2(const Block& blk, const double (&g)[3][3],
                                                                      double thr_d, float thr, float lower,
                                                                      std::uint32_t* cb, std::uint32_t* ce,
                                                                      const Query& q, std::size_t cnt) {
    return pass_body<true>(blk, g, thr_d, thr, lower, cb, ce, q, cnt);
  }
#endif

  /// Like filter, from the distances D[b, e) stored by an earlier filter of the same
  /// query: appends the points with lower < d <= thr.
  static std::size_t filter_stored(const float* D, const std::uint32_t* ID, std::size_t b, std::size_t e, float lower,
                                   float thr, std::uint32_t self, std::uint32_t* cd, std::uint32_t* ci, std::size_t cnt) {
#if defined(__SSE2__)
    const __m128 vl = _mm_set1_ps(lower), vt = _mm_set1_ps(thr);
    for (std::size_t i = b; i < e; i += 4) {
      const __m128 dd = _mm_loadu_ps(D + i);
      unsigned mask = static_cast<unsigned>(_mm_movemask_ps(_mm_and_ps(_mm_cmple_ps(dd, vt), _mm_cmpgt_ps(dd, vl))));
      if (e - i < 4) mask &= (1u << (e - i)) - 1u;
      while (mask) {
        const unsigned j = static_cast<unsigned>(__builtin_ctz(mask));
        mask &= mask - 1u;
        const std::uint32_t id = ID[i + j];
        cd[cnt] = bits(D[i + j]);
        ci[cnt] = id;
        cnt += id != self;
      }
    }
#else
    for (std::size_t i = b; i < e; ++i) {
      const float dd = D[i];
      cd[cnt] = bits(dd);
      ci[cnt] = ID[i];
      cnt += (dd <= thr) & (dd > lower) & (ID[i] != self);
    }
#endif
    return cnt;
  }

#if defined(__SSE2__)
  /// rank[i] = number of j in [0, n) with cd[j] < cd[i], for i in [0, 4 V) (entries
  /// from n on are padding); V counters in registers, one broadcast per candidate.
  template <int V>
  static void ranks(const std::uint32_t* cd, std::size_t n, std::uint32_t* rank) {
    const __m128i* H = reinterpret_cast<const __m128i*>(cd);
    __m128i acc[V];
    for (int v = 0; v < V; ++v) acc[v] = _mm_setzero_si128();
    for (std::size_t j = 0; j < n; ++j) {
      const __m128i hj = _mm_set1_epi32(static_cast<int>(cd[j]));
      for (int v = 0; v < V; ++v) acc[v] = _mm_sub_epi32(acc[v], _mm_cmpgt_epi32(_mm_loadu_si128(H + v), hj));
    }
    for (int v = 0; v < V; ++v) _mm_store_si128(reinterpret_cast<__m128i*>(rank) + v, acc[v]);
  }
#endif

  /// The k smallest of the n candidates (cd, ci) by (distance, id), nearest first, into
  /// (ri, rd). Up to rank_max candidates: each one's rank is the number of candidates
  /// before it (branch-free, 4 compares at a time; equal distances, rare, take the
  /// path below), and it is written at that rank; more than that many
  /// (a loose first threshold): nth_element on 64-bit keys, then a sort of k.
  /// cd and ci need room for 7 entries past n (vector reads); keys for n entries.
  static void select_k(std::uint32_t* cd, std::uint32_t* ci, std::size_t n, std::size_t k, std::uint64_t* keys,
                       std::uint32_t* ri, float* rd) {
#if defined(__SSE2__)
    if (n <= rank_max) {
      const std::size_t n4 = (n + 3) & ~std::size_t{3};
      alignas(32) std::uint32_t rank[rank_max];
#if defined(SYLVA_GRID_AVX2)
      if (avx2()) {
        const std::size_t n8 = (n + 7) & ~std::size_t{7};
        switch (n8 / 8) {
#define SYLVA_GRID_RANK8(V) \
  case V: ranks_avx2<V>(cd, n, rank); break;
          SYLVA_GRID_RANK8(1) SYLVA_GRID_RANK8(2) SYLVA_GRID_RANK8(3) SYLVA_GRID_RANK8(4)
          SYLVA_GRID_RANK8(5) SYLVA_GRID_RANK8(6) SYLVA_GRID_RANK8(7) SYLVA_GRID_RANK8(8)
#undef SYLVA_GRID_RANK8
          default: break;
        }
      } else
#endif
      switch (n4 / 4) {
#define SYLVA_GRID_RANK(V) \
  case V: ranks<V>(cd, n, rank); break;
        SYLVA_GRID_RANK(1) SYLVA_GRID_RANK(2) SYLVA_GRID_RANK(3) SYLVA_GRID_RANK(4)
        SYLVA_GRID_RANK(5) SYLVA_GRID_RANK(6) SYLVA_GRID_RANK(7) SYLVA_GRID_RANK(8)
        SYLVA_GRID_RANK(9) SYLVA_GRID_RANK(10) SYLVA_GRID_RANK(11) SYLVA_GRID_RANK(12)
        SYLVA_GRID_RANK(13) SYLVA_GRID_RANK(14) SYLVA_GRID_RANK(15) SYLVA_GRID_RANK(16)
#undef SYLVA_GRID_RANK
        default: break;
      }
      std::uint32_t out_i[rank_max], out_d[rank_max];
      std::size_t rank_sum = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t r = rank[i];
        rank_sum += r;
        out_i[r] = ci[i];
        out_d[r] = cd[i];
      }
      // the ranks (candidates strictly nearer) are a permutation of 0..n-1 exactly when
      // no two distances are equal; equal distances (rare) need the id tie rule below
      if (rank_sum == n * (n - 1) / 2) {
        for (std::size_t j = 0; j < k; ++j) {
          ri[j] = out_i[j];
          rd[j] = from_bits(out_d[j]);
        }
        return;
      }
    }
#endif
    for (std::size_t j = 0; j < n; ++j) keys[j] = (std::uint64_t{cd[j]} << 32) | (ci[j]);
    if (n > k) std::nth_element(keys, keys + (k - 1), keys + n);
    std::sort(keys, keys + k);
    for (std::size_t j = 0; j < k; ++j) {
      ri[j] = static_cast<std::uint32_t>(keys[j]);
      rd[j] = from_bits(static_cast<std::uint32_t>(keys[j] >> 32));
    }
  }

  /// Per-thread key buffers: 0 for knn_range, 1 for knn_slot (which knn_range's
  /// fallback may call while knn_range holds a pointer into buffer 0).
  static std::vector<std::uint64_t>& keys_buffer(int which) {
    thread_local std::vector<std::uint64_t> buf[2] = {std::vector<std::uint64_t>(1024), std::vector<std::uint64_t>(1024)};
    return buf[which];
  }

  void setup(const double lo[3], double h) {
    h_ = h;
    inv_h_ = 1.0 / h;
    slack_ = 1e-6 * h;
    for (int d = 0; d < 3; ++d) {
      lo_[d] = lo[d];
      dim_[d] = static_cast<int>(std::floor((hi_of(d) - lo[d]) * inv_h_)) + 1;
    }
  }
  double hi_of(int d) const { return hi_[d]; }

  std::uint32_t cell_of(const Scalar* p) const {
    std::size_t c[3];
    for (int d = 0; d < 3; ++d) {
      const double f = (static_cast<double>(p[d]) - lo_[d]) * inv_h_;
      if (!(f >= 0.0) || f >= static_cast<double>(dim_[d])) return outside;
      c[d] = std::min<std::size_t>(static_cast<std::size_t>(dim_[d] - 1), static_cast<std::size_t>(f));
    }
    return static_cast<std::uint32_t>((c[1] * dim_[0] + c[0]) * dim_[2] + c[2]);
  }

  std::size_t count_nonempty(const Scalar* xyz, std::vector<std::uint32_t>& cell) {
    const std::size_t cells = static_cast<std::size_t>(dim_[0]) * dim_[1] * dim_[2];
    std::vector<std::uint8_t> seen(cells, 0);
    std::size_t ne = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      cell[i] = cell_of(xyz + 3 * i);
      if (cell[i] != outside && !seen[cell[i]]) {
        seen[cell[i]] = 1;
        ++ne;
      }
    }
    return ne;
  }

  /// Shrinks [lo, hi] to the 0.1 % and 99.9 % quantiles of each axis, widened by 10 %
  /// of their spread (so that the ordinary tails stay inside and only far outliers
  /// are left out).
  void clip_quantiles(const Scalar* xyz, std::size_t n, double lo[3], double hi[3]) {
    std::vector<Scalar> v(n);
    const std::size_t a = n / 1000, b = n - 1 - n / 1000;
    for (int d = 0; d < 3; ++d) {
      for (std::size_t i = 0; i < n; ++i) v[i] = xyz[3 * i + d];
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(a), v.end());
      const double qa = static_cast<double>(v[a]);
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(b), v.end());
      const double qb = static_cast<double>(v[b]);
      lo[d] = std::max(lo[d], qa - 0.1 * (qb - qa));
      hi[d] = std::min(hi[d], qb + 0.1 * (qb - qa));
      hi_[d] = hi[d];
    }
  }

  std::size_t n_ = 0;
  bool usable_ = false;
  double lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};
  double h_ = 1, inv_h_ = 1, slack_ = 0;
  // a bound b (m²) rules a cell out when b * keep_ > worst: float distances carry a
  // relative error of a few 1e-7, so the margin 1e-5 can never drop a candidate
  static constexpr double keep_ = 1.0 - 1e-5;
  int dim_[3] = {1, 1, 1};
  std::size_t outside_ = 0;
  std::vector<std::uint32_t> start_;
  std::vector<Scalar> x_, y_, z_;
  std::vector<std::uint32_t> id_, pt_, slot_;
  mutable std::atomic<Scalar> last_kth_{std::numeric_limits<Scalar>::infinity()};  // see knn_range
};

}  // namespace detail
}  // namespace spatial
}  // namespace sylva
