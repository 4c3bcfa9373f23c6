// SPDX-License-Identifier: BSD-3-Clause
// coopkin-view: the pose checker for robot descriptions. It loads the chain (or the two arms of a cell) the way
// coopkin::load_urdf does and writes one viewer page that shows it with a slider per joint (limits from the file)
// and every frame labelled by its link, so a reader sees at once whether the loaded chain is the robot they mean.
//   coopkin-view ROBOT.urdf --base LINK --tip LINK [-o OUT.html]
//   coopkin-view CELL.urdf --master-base LINK --master-tip LINK --slave-base LINK --slave-tip LINK [-o OUT.html]
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <coopkin/replay.hpp>
#include <coopkin/urdf.hpp>

namespace {

void usage(std::FILE* f) {
  std::fprintf(
      f,
      "usage: coopkin-view ROBOT.urdf --base LINK --tip LINK [-o OUT.html] [--template FILE]\n"
      "       coopkin-view CELL.urdf --master-base LINK --master-tip LINK --slave-base LINK --slave-tip LINK\n"
      "                    [-o OUT.html] [--template FILE]\n"
      "       coopkin-view ROBOT.urdf --links     (list the description's links)\n"
      "Writes a self-contained viewer page (default: ROBOTNAME_view.html) showing the chain from base to\n"
      "tip, one slider per joint within its limits, each joint frame labelled by its link (docs/viewer.md).\n"
      "Exit status: 0 written, 1 the description or the page could not be read or written, 2 a usage error.\n");
}

[[noreturn]] void usage_error(const std::string& m) {
  std::fprintf(stderr, "coopkin-view: %s (see --help)\n", m.c_str());
  std::exit(2);
}

bool readable(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f) std::fclose(f);
  return f != nullptr;
}

/// The viewer template: --template, COOPKIN_VIEWER_TEMPLATE in the environment, the installed one beside this
/// program (bin/../share/coopkin/viewer), the build tree's.
std::string find_template(const std::string& given, const char* argv0) {
  if (!given.empty()) return given;
  if (const char* env = std::getenv("COOPKIN_VIEWER_TEMPLATE")) return env;
  const std::string self = argv0;
  const std::size_t slash = self.rfind('/');
  if (slash != std::string::npos) {
    const std::string installed = self.substr(0, slash) + "/../" + COOPKIN_VIEWER_INSTALLED;
    if (readable(installed)) return installed;
  }
  return COOPKIN_VIEWER_TEMPLATE;  // the build tree's page (the error names it when it is gone)
}

/// The arm of chain `c` between links base and tip, its joint frames labelled by their child links.
coopkin::replay::Arm arm_of(const coopkin::UrdfModel& model, const std::string& name, const coopkin::ChainXd& c,
                            const std::string& base, const std::string& tip,
                            const coopkin::Pose<double>& world_T_base) {
  coopkin::replay::Arm a = coopkin::replay::arm_of(name, c, world_T_base);
  for (int i = 0; i < c.size(); ++i) {
    const auto j = model.urdfdom().getJoint(c.joint_name(i));
    a.frame_labels[static_cast<std::size_t>(i)] = j ? j->child_link_name : c.joint_name(i);
  }
  a.base_label = base;
  a.tool_label = tip;
  return a;
}

/// Start values: 0 where the range holds it, else the nearer limit (printed).
Eigen::VectorXd start_values(const coopkin::replay::Arm& a) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(a.joints.size()));
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const auto& l = a.joints[i].limits();
    if (0.0 < l.lower || 0.0 > l.upper) {
      q(static_cast<Eigen::Index>(i)) = 0.0 < l.lower ? l.lower : l.upper;
      std::printf("  %s %s: 0 is outside [%g, %g]; it starts at %g\n", a.name.c_str(), a.joint_names[i].c_str(),
                  l.lower, l.upper, q(static_cast<Eigen::Index>(i)));
    }
  }
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  std::string urdf, base, tip, mbase, mtip, sbase, stip, out, tpl;
  bool links = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--base")
      base = next();
    else if (a == "--tip")
      tip = next();
    else if (a == "--master-base")
      mbase = next();
    else if (a == "--master-tip")
      mtip = next();
    else if (a == "--slave-base")
      sbase = next();
    else if (a == "--slave-tip")
      stip = next();
    else if (a == "-o" || a == "--output") {
      out = next();
      if (out.empty()) usage_error(a + " needs a file name");
    } else if (a == "--template")
      tpl = next();
    else if (a == "--links")
      links = true;
    else if (!a.empty() && a[0] == '-')
      usage_error("unknown option '" + a + "'");
    else if (urdf.empty())
      urdf = a;
    else
      usage_error("one robot description only (got '" + urdf + "' and '" + a + "')");
  }
  if (urdf.empty()) usage_error("no robot description given");
  const bool cell = !mbase.empty() || !mtip.empty() || !sbase.empty() || !stip.empty();
  if (!links) {
    if (cell && (mbase.empty() || mtip.empty() || sbase.empty() || stip.empty()))
      usage_error("a cell needs all four of --master-base, --master-tip, --slave-base, --slave-tip");
    if (cell && (!base.empty() || !tip.empty()))
      usage_error("--base/--tip are for one arm; a cell takes --master-*/--slave-*");
    if (!cell && (base.empty() || tip.empty())) usage_error("give --base LINK and --tip LINK (--links lists them)");
  }
  try {
    const coopkin::UrdfModel model = coopkin::load_urdf_model(urdf);
    if (links) {
      std::printf("%s: %s, root link %s\n", urdf.c_str(), model.name().c_str(), model.root_link().c_str());
      for (const std::string& l : model.link_names()) std::printf("  %s\n", l.c_str());
      return 0;
    }
    std::vector<coopkin::replay::Arm> arms;
    if (cell) {
      const auto pair = model.pair({mbase, mtip, coopkin::Pose<double>::Identity()},
                                   {sbase, stip, coopkin::Pose<double>::Identity()});
      arms.push_back(arm_of(model, "master", pair.master(), mbase, mtip, coopkin::Pose<double>::Identity()));
      arms.push_back(arm_of(model, "slave", pair.slave(), sbase, stip, pair.slave_base()));
    } else {
      arms.push_back(arm_of(model, model.name(), model.chain(base, tip), base, tip, coopkin::Pose<double>::Identity()));
    }
    coopkin::replay::Recorder rec(arms, 1);
    if (!rec.valid()) {
      std::fprintf(stderr, "coopkin-view: %s: an arm has more than 64 joints (the viewer's limit)\n", urdf.c_str());
      return 1;
    }
    rec.set_mode("pose");
    rec.set_title(model.name() +
                  (cell ? ": " + mbase + " -> " + mtip + " and " + sbase + " -> " + stip : ": " + base + " -> " + tip));
    const Eigen::VectorXd q0 = start_values(arms[0]);
    const Eigen::VectorXd none;
    if (cell)
      rec.record(0.0, q0, none, start_values(arms[1]), none);
    else
      rec.record(0.0, q0, none);
    if (out.empty()) {  // from the robot's name, as a file name in this directory (no path, no odd characters)
      std::string name = model.name().empty() ? std::string("robot") : model.name();
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
      out = name + "_view.html";
    }
    const std::string page = find_template(tpl, argv[0]);
    if (out == page) usage_error("-o " + out + " is the viewer page itself: write the output elsewhere");
    const coopkin::replay::WriteResult w = rec.write_html(out, page);
    if (!w.ok) {
      std::fprintf(stderr, "coopkin-view: %s\n", w.error.c_str());
      return 1;
    }
    std::printf("wrote %s: %s", out.c_str(), model.name().c_str());
    for (const auto& a : arms)
      std::printf(", %s %zu joints (%s -> %s)", a.name.c_str(), a.joints.size(), a.base_label.c_str(),
                  a.tool_label.c_str());
    std::printf(" (viewer page %s)\n", page.c_str());
    return 0;
  } catch (const coopkin::UrdfError& e) {
    std::fprintf(stderr, "coopkin-view: %s\n", e.what());
    return 1;
  }
}
