// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file text.hpp
/// printf-style formatting of one number into a std::string, for the program's messages.

#include <cstdio>
#include <string>

namespace bolt_nut {

inline std::string fmt(const char* f, double a) {
  char b[160];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

}  // namespace bolt_nut
