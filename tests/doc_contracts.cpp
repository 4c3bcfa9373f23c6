// SPDX-License-Identifier: BSD-3-Clause
// The documentation contract of the public API: every namespace-scope function in include/coopkin (outside
// detail/ and detail namespaces; status.hpp's enum helpers excepted) carries a doc comment with the six labels
//   Frames:  Units:  Sizes:  Pre:  Status:  Eq:
// (frames, units, sizes, preconditions, the statuses it can return, the paper equation it implements; "none" where
// a label does not apply). Prints every function that misses a label and fails if any does.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::printf("usage: doc_contracts <include/coopkin>\n");
    return 2;
  }
  const std::vector<std::string> labels = {"Frames:", "Units:", "Sizes:", "Pre:", "Status:", "Eq:"};
  // A function definition at namespace scope: starts in column 0 with a return type, then name(.
  const std::regex function_line(R"(^(?:inline |constexpr |static )*[A-Za-z_][\w:<>, ]*[\s&*]([a-z_][a-z0-9_]*)\()");
  int functions = 0, missing = 0;
  std::vector<fs::path> headers;
  for (const auto& e : fs::recursive_directory_iterator(argv[1]))
    if (e.path().extension() == ".hpp" && e.path().string().find("/detail/") == std::string::npos)
      headers.push_back(e.path());
  for (const fs::path& h : headers) {
    if (h.filename() == "status.hpp") continue;  // usable / to_string / worst: enum helpers, no kinematics
    std::ifstream in(h);
    std::string line, doc;
    int depth_detail = 0, lineno = 0;
    bool in_template_header = false;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.rfind("namespace detail", 0) == 0) ++depth_detail;
      if (depth_detail > 0 && line.find("}  // namespace detail") == 0) {
        --depth_detail;
        doc.clear();
        continue;
      }
      if (line.rfind("///", 0) == 0) {
        doc += line + "\n";
        continue;
      }
      if (line.rfind("template", 0) == 0) {
        in_template_header = line.find('>') == std::string::npos || line.back() == ',';
        continue;
      }
      if (in_template_header) {  // continuation of a multi-line template parameter list
        if (line.find('>') != std::string::npos) in_template_header = false;
        continue;
      }
      std::smatch m;
      if (depth_detail == 0 && std::regex_search(line, m, function_line) && line.find(';') == std::string::npos &&
          line.rfind("  ", 0) != 0 && line.rfind("#", 0) != 0 && line.find("operator") == std::string::npos) {
        ++functions;
        std::string absent;
        for (const auto& l : labels)
          if (doc.find(l) == std::string::npos) absent += " " + l;
        if (!absent.empty()) {
          ++missing;
          std::printf("%s:%d: %s() lacks%s\n", h.filename().string().c_str(), lineno, m[1].str().c_str(),
                      absent.c_str());
        }
      }
      doc.clear();
    }
  }
  std::printf("doc_contracts: %d public functions, %d missing labels\n", functions, missing);
  return functions > 30 && missing == 0 ? 0 : 1;
}
