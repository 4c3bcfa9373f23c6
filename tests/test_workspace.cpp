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
  ASSERT_TRUE(x.ok() && y.ok() && z.ok());
  const double half = std::sqrt(0.828 * 0.828 - 0.5 * 0.5);  // 0.65999 m
  EXPECT_NEAR(x.t_max, half, 1e-3);
  EXPECT_NEAR(x.t_min, -half, 1e-3);
  EXPECT_NEAR(0.5 + y.t_min, 0.172, 1e-3);
  EXPECT_NEAR(0.5 + y.t_max, 0.828, 1e-3);
  EXPECT_NEAR(z.t_max, half, 1e-3);
  // Reach alone gives a symmetric Z range; the paper's -549.78 mm lower bound needs a constraint it does not state.
  EXPECT_NEAR(z.t_min, -half, 1e-3);
  std::printf("[ workspace ] X (%.2f, %.2f) mm at Y = 500, Y (%.2f, %.2f) mm, Z (%.2f, %.2f) mm at Y = 500\n",
              1e3 * x.t_min, 1e3 * x.t_max, 1e3 * (0.5 + y.t_min), 1e3 * (0.5 + y.t_max), 1e3 * z.t_min, 1e3 * z.t_max);
}

TEST(Workspace, PointsOutsideEitherReachAreRejected) {
  const auto cell = models::powercube_cell<double>();
  EXPECT_FALSE(cooperatively_reachable(cell, Vec3<double>(0, 0.1, 0)));  // beyond the slave's 0.828 m
  EXPECT_FALSE(cooperatively_reachable(cell, Vec3<double>(0, 0.9, 0)));  // beyond the master's
  EXPECT_TRUE(cooperatively_reachable(cell, Vec3<double>(0.1, 0.45, 0.3)));
  EXPECT_FALSE(cooperative_extent(cell, Vec3<double>(0, 2, 0), Vec3<double>(Vec3<double>::UnitX()), 1.0).ok());
}

// ---- Regression tests ---------------------- ----------------------------------------------------------------------

template <typename S>
class Workspace : public ::testing::Test {};
TYPED_TEST_SUITE(Workspace, Scalars, ScalarName);

/// Options a scalar can honour: float IK reaches 1e-5 m, not the default 1e-6 m.
template <typename S>
WorkspaceOptions<S> options_for() {
  WorkspaceOptions<S> o;
  if (std::is_same<S, float>::value) {
    o.position_tolerance = S(1e-4);
    o.resolution = S(1e-3);
  }
  return o;
}

// Regression: max_distance 1e20 gave [0, 0] with ok: the 64-step bisection bound stopped 5.4 m wide, and ok was
// reported anyway. The bisection now runs to the resolution (or says not_converged).
TYPED_TEST(Workspace, HugeMaxDistanceConvergesToTheExtent) {
  using S = TypeParam;
  const auto cell = models::powercube_cell<S>();
  const Vec3<S> mid(0, S(0.5), 0);
  const auto o = options_for<S>();
  const S half = std::sqrt(S(0.828 * 0.828 - 0.5 * 0.5));
  const S maxd = std::is_same<S, double>::value ? S(1e20) : S(1e20);
  for (S m : {maxd, std::numeric_limits<S>::max() / S(4)}) {
    const auto x = cooperative_extent(cell, mid, Vec3<S>(Vec3<S>::UnitX()), m, o);
    ASSERT_EQ(x.status, Status::ok) << m;
    EXPECT_TRUE(x.ok());
    EXPECT_NEAR(x.t_max, half, S(2) * o.resolution + S(1e-3)) << m;
    EXPECT_NEAR(x.t_min, -half, S(2) * o.resolution + S(1e-3)) << m;
    std::printf("[ workspace ] max_distance %.3g: X (%.2f, %.2f) mm\n", double(m), 1e3 * double(x.t_min),
                1e3 * double(x.t_max));
  }
}

// Regression: a direction of norm above ~1.3e154 normalised to a zero vector, so every "point" was the start and the
// extent came out as [-max_distance, max_distance] with ok. Any finite non-zero direction is a direction.
TYPED_TEST(Workspace, HugeDirectionIsNormalisedNotZero) {
  using S = TypeParam;
  const auto cell = models::powercube_cell<S>();
  const Vec3<S> mid(0, S(0.5), 0);
  const auto o = options_for<S>();
  const auto ref = cooperative_extent(cell, mid, Vec3<S>(Vec3<S>::UnitX()), S(1), o);
  ASSERT_TRUE(ref.ok());
  const bool dbl = std::is_same<S, double>::value;
  for (S k : {dbl ? S(1e200) : S(1e30), std::numeric_limits<S>::max(), dbl ? S(1e-200) : S(1e-30),
              std::numeric_limits<S>::denorm_min()}) {
    const auto e = cooperative_extent(cell, mid, Vec3<S>(k, 0, 0), S(1), o);
    ASSERT_EQ(e.status, Status::ok) << k;
    EXPECT_EQ(e.t_max, ref.t_max) << k;
    EXPECT_EQ(e.t_min, ref.t_min) << k;
    EXPECT_LT(e.t_max, S(0.7)) << k << ": the extent is the workspace's, not max_distance";
  }
  EXPECT_EQ(cooperative_extent(cell, mid, Vec3<S>::Zero().eval(), S(1), o).status, Status::invalid_input);
}

// Regression: WorkspaceOptions had no valid(). Every option at and beyond its bounds: the queries answer
// invalid_input for invalid options, and accept the bounds themselves.
TYPED_TEST(Workspace, InvalidOptionsAreInvalidInput) {
  using S = TypeParam;
  const auto cell = models::powercube_cell<S>();
  const Vec3<S> p(S(0.1), S(0.45), S(0.3)), x(Vec3<S>::UnitX());
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  std::vector<WorkspaceOptions<S>> bad;
  auto with = [&](auto f) {
    WorkspaceOptions<S> o = options_for<S>();
    f(o);
    bad.push_back(o);
  };
  for (int v : {0, -1, 10001, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()})
    with([&](WorkspaceOptions<S>& o) { o.seeds = v; });
  for (int v : {0, -1, 100001, std::numeric_limits<int>::max()})
    with([&](WorkspaceOptions<S>& o) { o.ik_iterations = v; });
  with([&](WorkspaceOptions<S>& o) { o.rng_seed = 0u; });
  for (S v : {S(0), S(-1e-6), -std::numeric_limits<S>::min(), nan, inf, -inf}) {
    with([&](WorkspaceOptions<S>& o) { o.position_tolerance = v; });
    with([&](WorkspaceOptions<S>& o) { o.resolution = v; });
  }
  for (const auto& o : bad) {
    EXPECT_FALSE(o.valid());
    EXPECT_EQ(position_reachable(cell.master(), p, o).status, Status::invalid_input);
    EXPECT_EQ(cooperatively_reachable(cell, p, o).status, Status::invalid_input);
    const auto e = cooperative_extent(cell, p, x, S(1), o);
    EXPECT_EQ(e.status, Status::invalid_input);
    EXPECT_FALSE(e.ok());
    EXPECT_EQ(e.t_min, S(0));
    EXPECT_EQ(e.t_max, S(0));
  }
  // The bounds themselves are valid.
  std::vector<WorkspaceOptions<S>> good;
  auto good_with = [&](auto f) {
    WorkspaceOptions<S> o = options_for<S>();
    f(o);
    good.push_back(o);
  };
  good_with([](WorkspaceOptions<S>& o) { o.seeds = 1; });
  good_with([](WorkspaceOptions<S>& o) { o.seeds = 10000; });
  good_with([](WorkspaceOptions<S>& o) { o.ik_iterations = 1; });
  good_with([](WorkspaceOptions<S>& o) { o.ik_iterations = 100000; });
  good_with([](WorkspaceOptions<S>& o) { o.rng_seed = 1u; });
  good_with([](WorkspaceOptions<S>& o) { o.resolution = std::numeric_limits<S>::max(); });
  good_with([](WorkspaceOptions<S>& o) { o.position_tolerance = S(0.01); });
  for (const auto& o : good) EXPECT_TRUE(o.valid());
  EXPECT_TRUE(cooperatively_reachable(cell, p, good.front()).ok());
  EXPECT_EQ(position_reachable(cell.master(), p, good[4]).status, Status::ok);
  // A resolution as large as the search: the interval is already below it, so [0, 0] is correct to it.
  const auto coarse = cooperative_extent(cell, p, x, S(1), good[5]);
  EXPECT_EQ(coarse.status, Status::ok);
  // Other malformed arguments: their own statuses.
  const auto o = options_for<S>();
  EXPECT_EQ(position_reachable(cell.master(), Vec3<S>(nan, 0, 0), o).status, Status::non_finite_input);
  EXPECT_EQ(cooperative_extent(cell, p, Vec3<S>(nan, 0, 0), S(1), o).status, Status::non_finite_input);
  EXPECT_EQ(cooperative_extent(cell, p, x, inf, o).status, Status::non_finite_input);
  EXPECT_EQ(cooperative_extent(cell, p, x, S(0), o).status, Status::invalid_input);
  EXPECT_EQ(cooperative_extent(cell, p, x, S(-1), o).status, Status::invalid_input);
  EXPECT_EQ(cooperative_extent(cell, Vec3<S>(0, 2, 0), x, S(1), o).status, Status::unreachable);
  EXPECT_EQ(position_reachable(cell.master(), Vec3<S>(0, 2, 0), o).status, Status::unreachable);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
