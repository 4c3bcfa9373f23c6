// SPDX-License-Identifier: BSD-3-Clause
// The paper's cooperative workspace for the PowerCube cell: X in (-659.99, 659.99) mm at Y = 500 mm and
// Y in (172, 828) mm, reproduced by probing reachability (position IK, multi-start) along lines.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

TEST(Workspace, PaperCellExtents) {
  const auto cell = models::powercube_cell<double>();
  const Vec3<double> mid(0, 0.5, 0);
  const auto x = cooperative_extent(cell, mid, Vec3<double>(Vec3<double>::UnitX()), 1.0);
  const auto y = cooperative_extent(cell, mid, Vec3<double>(Vec3<double>::UnitY()), 1.0);
  const auto z = cooperative_extent(cell, mid, Vec3<double>(Vec3<double>::UnitZ()), 1.0);
  ASSERT_TRUE(x.ok && y.ok && z.ok);
  const double half = std::sqrt(0.828 * 0.828 - 0.5 * 0.5);  // 0.65999 m
  EXPECT_NEAR(x.t_max, half, 1e-3);
  EXPECT_NEAR(x.t_min, -half, 1e-3);
  EXPECT_NEAR(0.5 + y.t_min, 0.172, 1e-3);
  EXPECT_NEAR(0.5 + y.t_max, 0.828, 1e-3);
  EXPECT_NEAR(z.t_max, half, 1e-3);
  // Reach alone gives a symmetric Z range; the paper's -549.78 mm lower bound needs a constraint it does not state.
  EXPECT_NEAR(z.t_min, -half, 1e-3);
  std::printf("[ workspace ] X (%.2f, %.2f) mm at Y = 500, Y (%.2f, %.2f) mm, Z (%.2f, %.2f) mm at Y = 500\n",
              1e3 * x.t_min, 1e3 * x.t_max, 1e3 * (0.5 + y.t_min), 1e3 * (0.5 + y.t_max), 1e3 * z.t_min,
              1e3 * z.t_max);
}

TEST(Workspace, PointsOutsideEitherReachAreRejected) {
  const auto cell = models::powercube_cell<double>();
  EXPECT_FALSE(cooperatively_reachable(cell, Vec3<double>(0, 0.1, 0)));    // beyond the slave's 0.828 m
  EXPECT_FALSE(cooperatively_reachable(cell, Vec3<double>(0, 0.9, 0)));    // beyond the master's
  EXPECT_TRUE(cooperatively_reachable(cell, Vec3<double>(0.1, 0.45, 0.3)));
  EXPECT_FALSE(cooperative_extent(cell, Vec3<double>(0, 2, 0), Vec3<double>(Vec3<double>::UnitX()), 1.0).ok);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
