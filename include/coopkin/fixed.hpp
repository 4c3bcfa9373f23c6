// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file fixed.hpp
/// Fixed-size copies of run-time-sized chains (Eigen only: no urdfdom). A chain loaded from URDF
/// (coopkin/urdf.hpp) or built at run time as a ChainXd becomes an allocation-free Chain<double, N> here; the
/// throwing overload `to_fixed<N>(chain)` (UrdfError on a size mismatch) lives in coopkin/urdf.hpp, which includes
/// this header.

#include <cstddef>

#include "chain.hpp"

namespace coopkin {

/// Fixed-size copy of a run-time-sized chain: the same joint frames and tool, bit for bit.
/// \param chain the chain to copy
/// \param out the copy; untouched when chain.size() != N
/// \return false (and `out` untouched) when the joint count is not N
template <int N>
bool to_fixed(const ChainXd& chain, Chain<double, N>& out) noexcept {
  static_assert(N > 0, "N must be a fixed joint count");
  if (chain.size() != N) return false;
  typename Chain<double, N>::Joints js{};
  for (int i = 0; i < N; ++i) js[static_cast<std::size_t>(i)] = chain.joint(i);
  out = Chain<double, N>(js, chain.tool());
  return true;
}

}  // namespace coopkin
