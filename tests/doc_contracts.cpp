// SPDX-License-Identifier: BSD-3-Clause
// The documentation contract of the public API, in Doxygen's own commands. For every namespace-scope function in
// include/coopkin (outside detail/ and detail namespaces; status.hpp's enum helpers excepted):
//   - a doc comment whose first line is a brief (text, not a command);
//   - \return when it returns non-void; a …Result's \return names the statuses it can carry (at least one Status
//     enumerator), unless the comment has a \see of a function whose \return does;
//   - \param NAME (or \param a, b) for every named parameter of its signature, parsed across lines (template
//     parameters excepted), and no \param for a name the signature does not have;
//   - no old-style `/// - Frames: / Units: / Sizes: / Pre: / Status: / Eq: / Contract:` bullet labels;
//   - no filler: a \param, \return or \pre that says nothing, "none", "unchanged", "as NAME" or "see NAME" alone,
//     and no \pre "none ..." (a checked input is answered with a status: that belongs under \return);
//   - every \see NAME and `Contract: as NAME` names a public function or type that exists (A::b: a member of A);
//   - text after the first command is a continuation (indented), not a new paragraph Doxygen would glue to it.
// Prints every offence as file:line and fails if there is one.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// A code line without its string/char literals' contents and without a trailing // comment.
std::string code_only(const std::string& line) {
  std::string out;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' || c == '\'') {
      out += c;
      for (++i; i < line.size() && line[i] != c; ++i)
        if (line[i] == '\\') ++i;
      out += c;
    } else if (c == '/' && i + 1 < line.size() && line[i + 1] == '/') {
      break;
    } else {
      out += c;
    }
  }
  return out;
}

// Index of the bracket closing the one at `open` (same kind), or npos.
std::size_t matching(const std::string& s, std::size_t open) {
  const char o = s[open], c = o == '(' ? ')' : o == '<' ? '>' : o == '[' ? ']' : '}';
  int depth = 0, paren = 0;
  for (std::size_t i = open; i < s.size(); ++i) {
    if (o == '<' && (s[i] == '(' || s[i] == ')')) {  // a > inside parentheses of a template argument compares
      paren += s[i] == '(' ? 1 : -1;
      continue;
    }
    if (o == '<' && paren > 0) continue;
    if (s[i] == o) ++depth;
    if (s[i] == c && --depth == 0) return i;
  }
  return std::string::npos;
}

// Top-level comma-separated pieces of a parameter list.
std::vector<std::string> split_params(const std::string& s) {
  std::vector<std::string> out;
  int depth = 0;
  std::string cur;
  for (char c : s) {
    if (c == '(' || c == '<' || c == '[' || c == '{') ++depth;
    if (c == ')' || c == '>' || c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!trim(cur).empty()) out.push_back(trim(cur));
  return out;
}

// The name of one parameter ("" when unnamed): its last identifier, if something other than cv-qualifiers precedes
// it and it is not a built-in type.
std::string param_name(std::string p) {
  int depth = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {  // drop a default argument
    const char c = p[i];
    if (c == '(' || c == '<' || c == '[' || c == '{') ++depth;
    if (c == ')' || c == '>' || c == ']' || c == '}') --depth;
    if (c == '=' && depth == 0) {
      p = p.substr(0, i);
      break;
    }
  }
  p = trim(p);
  if (p.empty() || p == "void" || p == "...") return "";
  if (!ident_char(p.back())) return "";
  std::size_t b = p.size();
  while (b > 0 && ident_char(p[b - 1])) --b;
  const std::string name = p.substr(b);
  std::string type = p.substr(0, b);
  for (const char* kw : {"const", "volatile", "typename", "struct", "class"})
    type = std::regex_replace(type, std::regex(std::string("\\b") + kw + "\\b"), "");
  static const std::set<std::string> builtin = {"int",  "long",     "short",  "char", "double", "float",
                                                "bool", "unsigned", "signed", "auto", "size_t", "void"};
  if (trim(type).empty() || builtin.count(name)) return "";
  return name;
}

struct DocLine {
  int line;
  std::string text;  // without the leading "///" and one space
};

struct Entry {
  std::string file, name, return_type;
  int line;
  std::vector<DocLine> doc;
  std::vector<std::string> params;
};

struct Command {
  int line;
  std::string name, text;  // name: "param", "return", "pre", "see", ...; text: with its continuation lines
};

std::vector<Command> commands_of(const Entry& e) {
  std::vector<Command> out;
  static const std::regex cmd(R"(^[\\@](\w+)\s*(.*)$)");
  for (const DocLine& d : e.doc) {
    std::smatch m;
    const std::string t = d.text;
    if (std::regex_match(t, m, cmd)) {
      out.push_back({d.line, m[1].str(), m[2].str()});
    } else if (!out.empty() && !trim(t).empty()) {
      out.back().text += " " + trim(t);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::printf("usage: doc_contracts <include/coopkin>\n");
    return 2;
  }
  std::vector<fs::path> headers;
  for (const auto& e : fs::recursive_directory_iterator(argv[1]))
    if (e.path().extension() == ".hpp" && e.path().string().find("/detail/") == std::string::npos)
      headers.push_back(e.path());
  std::sort(headers.begin(), headers.end());

  std::vector<Entry> entries;
  std::set<std::string> types, members;  // targets a \see may name besides the functions
  std::set<std::string> statuses;        // the Status enumerators
  const std::regex type_decl(R"(\b(?:struct|class|enum class|enum|using)\s+([A-Za-z_]\w*))");
  const std::regex member_decl(R"(^\s{2,}(?:[\w:<>,&\*\[\] ]+[\s&\*])?([a-z_]\w*)\()");
  const std::regex not_a_declaration(R"(^\s*(return|if|for|while|switch|else|case|do|using|static_assert)\b)");
  const std::regex enumerator(R"(^  ([a-z_]+)(?: = \d+)?,)");
  for (const fs::path& h : headers) {
    std::ifstream in(h);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    const bool is_status = h.filename() == "status.hpp";
    bool in_status_enum = false;
    std::vector<std::string> ns;  // namespace stack
    std::vector<DocLine> doc;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string& line = lines[i];
      const int lineno = static_cast<int>(i) + 1;
      if (is_status) {
        if (starts_with(line, "enum class Status")) in_status_enum = true;
        std::smatch m;
        if (in_status_enum && std::regex_search(line, m, enumerator)) statuses.insert(m[1].str());
        if (in_status_enum && starts_with(line, "};")) in_status_enum = false;
      }
      if (!starts_with(trim(line), "//")) {
        const std::string code = code_only(line);
        std::smatch m;
        for (auto it = std::sregex_iterator(code.begin(), code.end(), type_decl); it != std::sregex_iterator(); ++it)
          types.insert((*it)[1].str());
        if (std::regex_search(code, m, member_decl) && !std::regex_search(code, not_a_declaration))
          members.insert(m[1].str());
      }
      if (starts_with(line, "///")) {
        std::string t = line.substr(3);
        if (starts_with(t, " ")) t = t.substr(1);
        doc.push_back({lineno, t});
        continue;
      }
      if (starts_with(line, "}") && line.find("// namespace") != std::string::npos) {
        if (!ns.empty()) ns.pop_back();
        doc.clear();
        continue;
      }
      if (line.empty() || std::isspace(static_cast<unsigned char>(line[0])) || starts_with(line, "//") ||
          starts_with(line, "#") || starts_with(line, "}")) {
        doc.clear();
        continue;
      }
      // A declaration starting in column 0: gather it up to its body or its ';'.
      std::string decl;
      std::size_t j = i;
      bool done = false;
      for (int paren = 0; j < lines.size() && j < i + 40 && !done; ++j) {
        const std::string c = code_only(lines[j]);
        for (char ch : c) {
          if (ch == '(') ++paren;
          if (ch == ')') --paren;
          if (paren == 0 && (ch == '{' || ch == ';')) {
            done = true;
            break;
          }
          decl += ch;
        }
        decl += ' ';
      }
      decl = trim(decl);
      if (starts_with(decl, "namespace")) {
        ns.push_back(trim(decl.substr(9)));
        doc.clear();
        continue;
      }
      const bool in_detail =
          std::any_of(ns.begin(), ns.end(), [](const std::string& n) { return n.find("detail") != std::string::npos; });
      // Strip template headers and attributes.
      for (bool again = true; again;) {
        again = false;
        if (starts_with(decl, "template")) {
          const std::size_t lt = decl.find('<');
          const std::size_t gt = lt == std::string::npos ? lt : matching(decl, lt);
          if (gt != std::string::npos) {
            decl = trim(decl.substr(gt + 1));
            again = true;
          }
        }
        if (starts_with(decl, "[[")) {
          const std::size_t close = matching(decl, 0);
          if (close != std::string::npos) {
            decl = trim(decl.substr(close + 1));
            again = true;
          }
        }
        for (const char* spec : {"inline ", "constexpr ", "static ", "explicit "})
          if (starts_with(decl, spec)) {
            decl = trim(decl.substr(std::string(spec).size()));
            again = true;
          }
      }
      std::smatch m;
      static const std::regex non_function(R"(^(struct|class|union|enum|using|typedef|static_assert|extern|friend)\b)");
      static const std::regex name_paren(R"(([A-Za-z_]\w*)\s*\()");
      std::string::const_iterator from = decl.begin();
      const bool is_function = !std::regex_search(decl, non_function) && decl.find("operator") == std::string::npos &&
                               std::regex_search(from, decl.cend(), m, name_paren);
      if (!is_function || in_detail || is_status) {
        doc.clear();
        continue;
      }
      const std::size_t name_pos = static_cast<std::size_t>(m.position(1));
      const std::size_t open = static_cast<std::size_t>(m.position(0) + m.length(0) - 1);
      const std::string name = m[1].str();
      std::string ret = trim(decl.substr(0, name_pos));
      const bool variable = decl.substr(0, open).find('=') != std::string::npos;
      const bool qualified = name_pos >= 1 && decl[name_pos - 1] == ':';
      if (variable || qualified || ret.empty() || !std::regex_match(name, std::regex("[a-z_][a-z0-9_]*"))) {
        doc.clear();
        continue;
      }
      const std::size_t close = matching(decl, open);
      Entry e{h.string(), name, ret, lineno, doc, {}};
      if (close != std::string::npos)
        for (const std::string& p : split_params(decl.substr(open + 1, close - open - 1))) {
          const std::string n = param_name(p);
          if (!n.empty()) e.params.push_back(n);
        }
      // An undocumented out-of-line definition of a function documented at its declaration in the same header
      // (urdf.hpp's entry points, declared once and defined below) is that function, not a new entry.
      const bool defines_declared = doc.empty() && std::any_of(entries.begin(), entries.end(), [&](const Entry& x) {
                                      return x.file == e.file && x.name == name && !x.doc.empty();
                                    });
      if (!defines_declared) entries.push_back(e);
      doc.clear();
      i = j - 1;
    }
  }

  std::map<std::string, std::vector<const Entry*>> functions;
  for (const Entry& e : entries)
    if (!e.doc.empty()) functions[e.name].push_back(&e);
  auto exists = [&](std::string target) {
    if (target.size() > 2 && target.compare(target.size() - 2, 2, "()") == 0) target.resize(target.size() - 2);
    const std::size_t q = target.rfind("::");
    if (q == std::string::npos) return functions.count(target) > 0 || types.count(target) > 0;
    const std::string owner = target.substr(0, q), member = target.substr(q + 2);
    const std::string last_owner = owner.substr(owner.rfind(':') == std::string::npos ? 0 : owner.rfind(':') + 1);
    return (types.count(last_owner) > 0 && (members.count(member) > 0 || types.count(member) > 0)) ||
           ((last_owner == "coopkin" || last_owner == "models" || last_owner == "replay") &&
            (functions.count(member) > 0 || types.count(member) > 0));
  };
  auto names_status = [&](const std::string& text) {
    for (const std::string& s : statuses)
      if (std::regex_search(text, std::regex("\\b" + s + "\\b"))) return true;
    return false;
  };

  int offences = 0, param_lines = 0;
  auto report = [&](const std::string& file, int line, const std::string& fn, const std::string& what) {
    ++offences;
    std::printf("%s:%d: %s(): %s\n", file.c_str(), line, fn.c_str(), what.c_str());
  };
  const std::regex old_label(R"(^\s*- (Frames|Units|Sizes|Pre|Status|Eq|Contract):)");
  const std::regex filler(
      R"(^(none|nothing|unchanged|n/a|(same )?as [\w:]+(\(\))?('s)?|see [\w:]+(\(\))?|the result)$)",
      std::regex::icase);
  const std::regex pre_none(R"(^none\b)", std::regex::icase);
  const std::regex contract(R"(Contract: as ([\w:]+))");
  const std::regex param_names(R"(^(?:\[(?:in|out|in,out)\]\s*)?([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*(.*)$)");
  const std::regex see_names(R"(^([\w:]+(?:\(\))?(?:\s*,\s*[\w:]+(?:\(\))?)*)(.*)$)");
  const std::regex identifier(R"([A-Za-z_]\w*)"), see_target(R"([\w:]+(\(\))?)");
  auto clean = [](std::string t) {
    t = trim(t);
    while (!t.empty() && (t.back() == '.' || t.back() == ';' || t.back() == ':')) t.pop_back();
    return trim(t);
  };

  for (const Entry& e : entries) {
    if (e.doc.empty()) {
      report(e.file, e.line, e.name, "no doc comment");
      continue;
    }
    const std::vector<Command> cmds = commands_of(e);
    const std::string first = trim(e.doc.front().text);
    if (first.empty() || first[0] == '\\' || first[0] == '@')
      report(e.file, e.doc.front().line, e.name, "no brief: the comment must start with a sentence");
    bool after_command = false;
    for (const DocLine& d : e.doc) {
      std::smatch m;
      if (std::regex_search(d.text, m, old_label))
        report(e.file, d.line, e.name, "old-style label bullet '- " + m[1].str() + ":' (use \\param/\\return/\\pre)");
      const std::string t = d.text;
      if (!t.empty() && (t[0] == '\\' || t[0] == '@')) {
        after_command = true;
      } else if (after_command && !t.empty() && t[0] != ' ') {
        report(e.file, d.line, e.name,
               "text after a command is glued to it by Doxygen: move it above the commands or indent it");
      } else if (t.empty()) {
        after_command = false;
      }
      const std::string code = t;
      for (auto it = std::sregex_iterator(code.begin(), code.end(), contract); it != std::sregex_iterator(); ++it)
        if (!exists((*it)[1].str()))
          report(e.file, d.line, e.name, "'Contract: as " + (*it)[1].str() + "' names no public function or type");
    }
    std::set<std::string> documented;
    bool has_return = false, return_names_status = false;
    std::vector<std::string> see_targets;
    for (const Command& c : cmds) {
      if (c.name == "param") {
        ++param_lines;
        std::smatch m;
        if (!std::regex_match(c.text, m, param_names)) {
          report(e.file, c.line, e.name, "\\param without a parameter name");
          continue;
        }
        std::string list = m[1].str();
        for (auto it = std::sregex_iterator(list.begin(), list.end(), identifier); it != std::sregex_iterator(); ++it) {
          const std::string n = it->str();
          if (std::find(e.params.begin(), e.params.end(), n) == e.params.end())
            report(e.file, c.line, e.name, "\\param " + n + ": no such parameter in the signature");
          documented.insert(n);
        }
        const std::string text = clean(m[2].str());
        if (text.empty() || std::regex_match(text, filler))
          report(e.file, c.line, e.name, "filler \\param (says nothing): " + list + " " + m[2].str());
      } else if (c.name == "return" || c.name == "returns") {
        has_return = true;
        return_names_status = return_names_status || names_status(c.text);
        const std::string text = clean(c.text);
        if (text.empty() || std::regex_match(text, filler))
          report(e.file, c.line, e.name, "filler \\return (says nothing): " + c.text);
        if (e.return_type == "void") report(e.file, c.line, e.name, "\\return on a void function");
      } else if (c.name == "pre") {
        const std::string text = clean(c.text);
        if (text.empty() || std::regex_match(text, filler) || std::regex_search(text, pre_none))
          report(e.file, c.line, e.name,
                 "filler \\pre: state a real precondition, or say under \\return how a checked input is answered");
      } else if (c.name == "see" || c.name == "sa") {
        std::smatch m;
        if (!std::regex_match(c.text, m, see_names)) {
          report(e.file, c.line, e.name, "\\see without a target");
          continue;
        }
        std::string list = m[1].str();
        for (auto it = std::sregex_iterator(list.begin(), list.end(), see_target); it != std::sregex_iterator(); ++it) {
          if (!exists(it->str()))
            report(e.file, c.line, e.name, "\\see " + it->str() + ": names no public function or type");
          else
            see_targets.push_back(it->str());
        }
      }
    }
    for (const std::string& p : e.params)
      if (!documented.count(p)) report(e.file, e.line, e.name, "no \\param for parameter '" + p + "'");
    if (e.return_type != "void" && !has_return) report(e.file, e.line, e.name, "returns a value but has no \\return");
    const bool returns_result = std::regex_search(e.return_type, std::regex(R"(\w*Result\b)"));
    if (returns_result && has_return && !return_names_status) {
      // A \see of a function whose \return names the statuses carries them.
      const bool inherited = std::any_of(see_targets.begin(), see_targets.end(), [&](const std::string& t) {
        const auto f = functions.find(t);
        if (f == functions.end()) return false;
        return std::any_of(f->second.begin(), f->second.end(), [&](const Entry* x) {
          for (const Command& c : commands_of(*x))
            if ((c.name == "return" || c.name == "returns") && names_status(c.text)) return true;
          return false;
        });
      });
      if (!inherited)
        report(e.file, e.line, e.name,
               "returns a " + e.return_type + " but its \\return names no status it can carry (ok, damped, ...)");
    }
  }
  std::printf("doc_contracts: %zu public functions, %d \\param lines, %zu statuses known, %d offences\n",
              entries.size(), param_lines, statuses.size(), offences);
  return entries.size() > 30 && statuses.size() >= 8 && offences == 0 ? 0 : 1;
}
