// A uniform hash grid over 3D points for radius queries, with points added at any time (the
// strand tracer queries the frame's oriented points and the strands traced so far). Cells
// are visited in a fixed order and points in insertion order, so results are
// deterministic. Metres; compute only.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace hair4d {

class PointGrid {
 public:
  // `cell_m` > 0: queries of radius ≤ cell_m visit 27 cells.
  explicit PointGrid(double cell_m) : inverse_cell_(1.0 / cell_m) {}

  void Insert(int index, const Eigen::Vector3f& p) {
    cells_[Key(Cell(p[0]), Cell(p[1]), Cell(p[2]))].push_back({index, p});
  }

  // Calls f(index, point, squared distance) for every point within `radius_m` of `p`.
  template <typename F>
  void ForEachWithin(const Eigen::Vector3f& p, double radius_m, F&& f) const {
    const float r2 = static_cast<float>(radius_m * radius_m);
    const int reach = static_cast<int>(std::ceil(radius_m * inverse_cell_));
    const int cx = Cell(p[0]), cy = Cell(p[1]), cz = Cell(p[2]);
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const auto it = cells_.find(Key(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (const Entry& e : it->second) {
            const float d2 = (e.point - p).squaredNorm();
            if (d2 <= r2) f(e.index, e.point, d2);
          }
        }
      }
    }
  }

 private:
  struct Entry {
    int index;
    Eigen::Vector3f point;
  };
  int Cell(float v) const { return static_cast<int>(std::floor(v * inverse_cell_)); }
  static int64_t Key(int x, int y, int z) {
    // 21 bits per axis: ±1e6 cells, ±1 km at 1 mm cells.
    const auto u = [](int v) { return static_cast<int64_t>(v + (1 << 20)) & ((1 << 21) - 1); };
    return (u(x) << 42) | (u(y) << 21) | u(z);
  }
  double inverse_cell_;
  std::unordered_map<int64_t, std::vector<Entry>> cells_;
};

}  // namespace hair4d
