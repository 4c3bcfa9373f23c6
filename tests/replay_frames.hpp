// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The frames of a coopkin recording (docs/viewer.md), read back from its text with strtod: one vector of numbers per
// frame, null as NaN. For the tests of replay.hpp and the viewer's fixture program (not a JSON parser: it reads what
// Recorder writes).
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace coopkin {
namespace test {

inline std::vector<std::vector<double>> recording_frames(const std::string& j) {
  std::vector<std::vector<double>> out;
  std::size_t i = j.find("\"frames\":[");
  if (i == std::string::npos) return out;
  i += 10;
  while (i < j.size() && j[i] == '[') {
    ++i;
    std::vector<double> f;
    while (j[i] != ']') {
      if (j.compare(i, 4, "null") == 0) {
        f.push_back(std::nan(""));
        i += 4;
      } else {
        char* end = nullptr;
        f.push_back(std::strtod(j.c_str() + i, &end));
        i = static_cast<std::size_t>(end - j.c_str());
      }
      if (j[i] == ',') ++i;
    }
    ++i;
    out.push_back(f);
    if (j[i] == ',') ++i;
  }
  return out;
}

}  // namespace test
}  // namespace coopkin
