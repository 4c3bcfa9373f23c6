// SPDX-License-Identifier: BSD-3-Clause
// The documentation contract of the public API: every namespace-scope function in include/coopkin (outside
// detail/ and detail namespaces; status.hpp's enum helpers excepted) carries a doc comment with the labels that map
// code to the paper,
//   Frames:  Status:  Eq:
// (its frames, the statuses it can return, the paper equation it implements), or a `Contract: as NAME` line that
// refers to another documented public function for the ones it does not state itself. Units:, Sizes: and Pre:
// (or \param lines) are optional. A label line must say something: one that says only "none", "unchanged" or
// "as NAME" is filler and fails, and so does a wrapped line of a label written as a new "- " bullet (it renders as
// a bogus list item). Prints every offence and fails if there is one.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::printf("usage: doc_contracts <include/coopkin>\n");
    return 2;
  }
  const std::vector<std::string> required = {"Frames:", "Status:", "Eq:"};
  const std::regex label_line(R"(^/// - (Frames|Units|Sizes|Pre|Status|Eq|Contract): (.*)$)");
  const std::regex bullet_line(R"(^/// - (.*)$)");
  const std::regex filler(R"(^(none|unchanged|as [A-Za-z_][\w:]*)\.?$)");
  const std::regex contract(R"(^as ([A-Za-z_]\w*))");
  // A function definition at namespace scope: starts in column 0 with a return type, then name(.
  const std::regex function_line(R"(^(?:inline |constexpr |static )*[A-Za-z_][\w:<>, ]*[\s&*]([a-z_][a-z0-9_]*)\()");
  struct Entry {
    std::string file, name, doc;
    int line;
  };
  std::vector<Entry> entries;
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
      if (depth_detail == 0 && std::regex_search(line, m, function_line) &&
          (line.find(';') == std::string::npos || !doc.empty()) && line.rfind("  ", 0) != 0 &&
          line.rfind("#", 0) != 0 && line.find("operator") == std::string::npos) {
        // An undocumented out-of-line definition of a function documented at its declaration in the same header
        // (urdf.hpp's entry points, declared once and defined below) is that function, not a new entry.
        const bool defines_declared =
            doc.empty() && std::any_of(entries.begin(), entries.end(), [&](const Entry& x) {
              return x.file == h.filename().string() && x.name == m[1].str() && !x.doc.empty();
            });
        if (!defines_declared) entries.push_back({h.filename().string(), m[1].str(), doc, lineno});
      }
      doc.clear();
    }
  }
  auto documented = [&](const std::string& name) {
    for (const Entry& e : entries)
      if (e.name == name && e.doc.find("- Frames:") != std::string::npos) return true;
    return false;
  };
  int offences = 0;
  auto report = [&](const Entry& e, const std::string& what) {
    ++offences;
    std::printf("%s:%d: %s(): %s\n", e.file.c_str(), e.line, e.name.c_str(), what.c_str());
  };
  int label_lines = 0;
  for (const Entry& e : entries) {
    std::istringstream doc(e.doc);
    std::string l, referred;
    bool in_labels = false;
    while (std::getline(doc, l)) {
      std::smatch m;
      if (std::regex_match(l, m, label_line)) {
        ++label_lines;
        in_labels = true;
        const std::string text = m[2].str();
        std::smatch c;
        if (m[1] == "Contract") {
          if (!std::regex_search(text, c, contract) || !documented(c[1].str()))
            report(e, "'Contract:' must say 'as NAME' of a documented public function: " + text);
          else
            referred = c[1].str();
        } else if (std::regex_match(text, filler)) {
          report(e, "filler label line (says nothing): " + l.substr(4));
        }
      } else if (in_labels && std::regex_match(l, bullet_line)) {
        report(e, "wrapped label line written as a new bullet (indent it instead): " + l.substr(4));
      } else if (l.rfind("///   ", 0) != 0) {
        in_labels = false;
      }
    }
    if (referred.empty())
      for (const auto& r : required)
        if (e.doc.find("- " + r) == std::string::npos) report(e, "lacks " + r);
  }
  std::printf("doc_contracts: %zu public functions, %d label lines, %d offences\n", entries.size(), label_lines,
              offences);
  return entries.size() > 30 && offences == 0 ? 0 : 1;
}
