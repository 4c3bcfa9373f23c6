// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file viewer_page.hpp
/// Where the examples find the viewer page that `--html` fills with a recording (coopkin/replay.hpp,
/// docs/viewer.md): the environment variable COOPKIN_VIEWER_TEMPLATE, else the page the build made (CMake passes
/// its path when COOPKIN_BUILD_VIEWER is on), else none.

#include <cstdlib>
#include <string>

namespace coopkin {
namespace examples {

inline std::string viewer_template() {
  if (const char* env = std::getenv("COOPKIN_VIEWER_TEMPLATE")) return env;
#ifdef COOPKIN_VIEWER_TEMPLATE
  return COOPKIN_VIEWER_TEMPLATE;
#else
  return std::string();
#endif
}

}  // namespace examples
}  // namespace coopkin
