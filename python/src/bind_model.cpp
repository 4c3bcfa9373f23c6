// SPDX-License-Identifier: BSD-3-Clause
// The model half of the Python module: statuses and limit flags, joints and chains, forward kinematics and
// Jacobians, the URDF loader and cell model, pairs, arm states and grasps. Chains and pairs are run-time sized
// (Eigen::Dynamic), in double.
#include <sstream>

#include <coopkin/cooperation.hpp>
#include <coopkin/kinematics.hpp>
#include <coopkin/urdf.hpp>

#include "convert.hpp"
#include "module.hpp"

namespace coopkin_py {

using namespace coopkin;
using Chain = ChainXd;
using Pair = PairXd;
using State = ArmState<double, Eigen::Dynamic>;

namespace {

py::array_t<bool> flags_of(const JointFlags<Eigen::Dynamic>& f, Limit kind) {
  py::array_t<bool> out(f.size());
  auto m = out.mutable_unchecked<1>();
  for (int i = 0; i < f.size(); ++i) m(i) = f.has(i, kind);
  return out;
}

ChainBox make_chain(const std::vector<Joint<double>>& joints, const py::object& tool, const py::object& names) {
  const Pose T = tool.is_none() ? Pose::Identity() : to_pose(tool, "tool");
  require_finite(T.matrix(), "tool");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (!joints[i].valid())
      throw py::value_error("Chain: joint " + std::to_string(i) +
                            " is not valid (zero or non-finite axis, origin not a rotation, or bad limits)");
  }
  if (joints.empty()) throw py::value_error("Chain: a chain needs at least one joint");
  std::vector<std::string> n;
  if (!names.is_none()) {
    if (py::isinstance<py::str>(names)) throw py::type_error("Chain: 'names' must be a list of strings, not a string");
    try {
      n = names.cast<std::vector<std::string>>();
    } catch (const py::cast_error&) {
      throw py::type_error("Chain: 'names' must be a list of strings (one per joint)");
    }
  }
  Chain chain = names.is_none() ? Chain(joints, T) : Chain(joints, T, n);
  if (!chain.valid()) throw py::value_error("Chain: 'tool' must be a rigid transform (a rotation and a translation)");
  if (names.is_none()) return ChainBox(std::move(chain));
  if (n.size() != joints.size())
    throw py::value_error("Chain: 'names' must have one name per joint (" + std::to_string(joints.size()) + "), got " +
                          std::to_string(n.size()));
  return ChainBox(std::move(chain));
}

ArmLinks arm_links(const py::handle& obj, const char* name) {
  if (py::isinstance<ArmLinks>(obj)) return obj.cast<ArmLinks>();
  if (py::isinstance<py::tuple>(obj) || py::isinstance<py::list>(obj)) {
    const py::sequence s = py::reinterpret_borrow<py::sequence>(obj);
    if ((s.size() == 2 || s.size() == 3) && py::isinstance<py::str>(s[0]) && py::isinstance<py::str>(s[1])) {
      ArmLinks a;
      a.base = s[0].cast<std::string>();
      a.tip = s[1].cast<std::string>();
      if (s.size() == 3) a.tool_offset = to_pose(s[2], name);
      return a;
    }
  }
  throw py::type_error(std::string("argument '") + name +
                       "' must be a coopkin.ArmLinks or a (base, tip[, tool_offset]) tuple of link names");
}

/// A status equals itself and its integer value (numpy's uint8 included).
bool status_equals(Status a, const py::object& b) {
  if (py::isinstance<Status>(b)) return a == b.cast<Status>();
  if (py::isinstance<py::bool_>(b) || !py::hasattr(b, "__index__")) return false;
  return py::int_(b.attr("__index__")()).cast<long long>() == static_cast<long long>(a);
}

/// A file path from a str or an os.PathLike; ValueError on an embedded NUL (which would cut the path short).
std::string path_of(const py::object& p, const char* name) {
  const py::object f = py::module_::import("os").attr("fspath")(p);
  if (!py::isinstance<py::str>(f)) throw py::type_error(std::string("argument '") + name + "' must be a str path");
  std::string s = f.cast<std::string>();
  if (s.find('\0') != std::string::npos)
    throw py::value_error(std::string("argument '") + name + "' holds a NUL character");
  return s;
}

}  // namespace

void check_chain_q(const Chain& chain, const VecX& q, const char* name) {
  if (q.size() != chain.size())
    throw py::value_error(std::string("argument '") + name + "' must have shape (" + std::to_string(chain.size()) +
                          ",) (the chain's joint count), got (" + std::to_string(q.size()) + ",)");
}

State make_state(const Eigen::Index n, const py::object& q, const py::object& qdot, const py::object& qddot) {
  State s(to_vector(q, "q", n));
  if (!qdot.is_none()) s.qdot = to_vector(qdot, "qdot", s.size());
  if (!qddot.is_none()) s.qddot = to_vector(qddot, "qddot", s.size());
  return s;
}

void bind_model(py::module_& m) {
  // ---- statuses and flags ------------------------------------------------------------------------------------------
  py::enum_<Status>(m, "Status",
                    "Outcome of a solve (status.hpp): ok and damped are usable, the rest are not. Compares equal "
                    "to its integer value (the batches' uint8 statuses: batch['status'] == Status.ok).")
      .value("ok", Status::ok)
      .value("damped", Status::damped)
      .value("singular", Status::singular)
      .value("not_converged", Status::not_converged)
      .value("unreachable", Status::unreachable)
      .value("joint_limit", Status::joint_limit)
      .value("invalid_input", Status::invalid_input)
      .value("non_finite_input", Status::non_finite_input)
      .def_property_readonly(
          "usable", [](Status s) { return usable(s); }, "ok or damped");
  {  // replace (not overload) the enum's strict comparisons: a status also equals its integer value
    py::object status_type = m.attr("Status");
    status_type.attr("__eq__") = py::cpp_function([](Status a, const py::object& b) { return status_equals(a, b); },
                                                  py::name("__eq__"), py::is_method(status_type), py::arg("other"));
    status_type.attr("__ne__") = py::cpp_function([](Status a, const py::object& b) { return !status_equals(a, b); },
                                                  py::name("__ne__"), py::is_method(status_type), py::arg("other"));
    status_type.attr("__hash__") = py::cpp_function([](Status a) { return static_cast<int>(a); }, py::name("__hash__"),
                                                    py::is_method(status_type));
  }
  m.def("usable", &usable, py::arg("status"), "True for Status.ok and Status.damped.");

  py::enum_<Limit>(m, "Limit", "A kind of joint limit (a bit of JointFlags; flags[i] names the kinds as text).")
      .value("none", Limit::none)
      .value("position", Limit::position)
      .value("velocity", Limit::velocity)
      .value("acceleration", Limit::acceleration)
      .value("step", Limit::step);

  py::class_<JointFlags<Eigen::Dynamic>>(m, "JointFlags",
                                         "Which joints would leave which limit; one entry per joint. The arrays "
                                         "position, velocity, acceleration, step and any_limit are numpy bools.")
      .def("__len__", &JointFlags<Eigen::Dynamic>::size)
      .def_property_readonly("position",
                             [](const JointFlags<Eigen::Dynamic>& f) { return flags_of(f, Limit::position); })
      .def_property_readonly("velocity",
                             [](const JointFlags<Eigen::Dynamic>& f) { return flags_of(f, Limit::velocity); })
      .def_property_readonly("acceleration",
                             [](const JointFlags<Eigen::Dynamic>& f) { return flags_of(f, Limit::acceleration); })
      .def_property_readonly("step", [](const JointFlags<Eigen::Dynamic>& f) { return flags_of(f, Limit::step); })
      .def_property_readonly("any_limit",
                             [](const JointFlags<Eigen::Dynamic>& f) { return flags_of(f, static_cast<Limit>(0xFF)); })
      .def(
          "any", [](const JointFlags<Eigen::Dynamic>& f) { return f.any(); }, "True when a joint has a flag")
      .def("none", &JointFlags<Eigen::Dynamic>::none, "True when no joint has a flag")
      .def_property_readonly("count", &JointFlags<Eigen::Dynamic>::count, "joints with a flag")
      .def_property_readonly("first", &JointFlags<Eigen::Dynamic>::first, "lowest flagged joint, -1 if none")
      .def_property_readonly("kinds", &JointFlags<Eigen::Dynamic>::kinds, "the union of the flags (a Limit)")
      .def(
          "__getitem__",
          [](const JointFlags<Eigen::Dynamic>& f, int i) {
            if (i < 0) i += f.size();
            if (i < 0 || i >= f.size()) throw py::index_error("joint index out of range");
            return std::string(to_string(f[i]));
          },
          "the kinds of joint i as text: 'none', 'velocity', 'position|acceleration', ...")
      .def("__repr__", [](const JointFlags<Eigen::Dynamic>& f) {
        std::string s = "JointFlags([";
        for (int i = 0; i < f.size(); ++i) s += std::string(i ? ", " : "") + to_string(f[i]);
        return s + "])";
      });

  py::class_<Diagnostics<double>>(m, "Diagnostics", "How a solve went (status.hpp): SI units, radians.")
      .def_readonly("min_singular_value", &Diagnostics<double>::min_singular_value)
      .def_readonly("damping", &Diagnostics<double>::damping)
      .def_readonly("residual_norm", &Diagnostics<double>::residual_norm)
      .def_readonly("acceleration_residual_norm", &Diagnostics<double>::acceleration_residual_norm)
      .def_readonly("task_scale", &Diagnostics<double>::task_scale,
                    "fraction of the demanded tool motion delivered (hold_limits; 1 otherwise)")
      .def_readonly("acceleration_task_scale", &Diagnostics<double>::acceleration_task_scale)
      .def_readonly("closure_position", &Diagnostics<double>::closure_position, "[m]")
      .def_readonly("closure_rotation", &Diagnostics<double>::closure_rotation, "[rad]")
      .def_readonly("iterations", &Diagnostics<double>::iterations)
      .def_readonly("restarts", &Diagnostics<double>::restarts)
      .def("__repr__", [](const Diagnostics<double>& d) {
        std::ostringstream s;
        s.precision(3);
        s << "Diagnostics(min_singular_value=" << d.min_singular_value << ", damping=" << d.damping
          << ", residual_norm=" << d.residual_norm << ", acceleration_residual_norm=" << d.acceleration_residual_norm
          << ", task_scale=" << d.task_scale << ", acceleration_task_scale=" << d.acceleration_task_scale
          << ", closure_position=" << d.closure_position << ", closure_rotation=" << d.closure_rotation
          << ", iterations=" << d.iterations << ", restarts=" << d.restarts << ")";
        return s.str();
      });

  // ---- joints and chains -------------------------------------------------------------------------------------------
  py::enum_<JointType>(m, "JointType").value("revolute", JointType::revolute).value("prismatic", JointType::prismatic);

  py::class_<JointLimits<double>>(m, "JointLimits", "Position [rad or m], speed and acceleration bounds (inf: none).")
      .def(py::init([](double lower, double upper, double velocity, double acceleration) {
             return JointLimits<double>{lower, upper, velocity, acceleration};
           }),
           py::arg("lower") = -INFINITY, py::arg("upper") = INFINITY, py::arg("velocity") = INFINITY,
           py::arg("acceleration") = INFINITY)
      .def_readwrite("lower", &JointLimits<double>::lower)
      .def_readwrite("upper", &JointLimits<double>::upper)
      .def_readwrite("velocity", &JointLimits<double>::velocity)
      .def_readwrite("acceleration", &JointLimits<double>::acceleration)
      .def("__repr__", [](const JointLimits<double>& l) {
        std::ostringstream s;
        s << "JointLimits(lower=" << l.lower << ", upper=" << l.upper << ", velocity=" << l.velocity
          << ", acceleration=" << l.acceleration << ")";
        return s.str();
      });

  py::class_<Joint<double>>(m, "Joint",
                            "One joint: its origin (4x4, in the previous joint's frame, at q = 0), its axis (in "
                            "its own frame, unit after construction) and its limits.")
      .def_static(
          "revolute",
          [](const py::object& origin, const py::object& axis, const JointLimits<double>& limits) {
            const Pose T = to_pose(origin, "origin");
            const Eigen::Vector3d a = to_fixed_vector<3>(axis, "axis");
            require_finite(T.matrix(), "origin");
            require_finite(a, "axis");
            return Joint<double>::revolute(T, a, limits);
          },
          py::arg("origin"), py::arg("axis"), py::arg("limits") = JointLimits<double>{})
      .def_static(
          "prismatic",
          [](const py::object& origin, const py::object& axis, const JointLimits<double>& limits) {
            const Pose T = to_pose(origin, "origin");
            const Eigen::Vector3d a = to_fixed_vector<3>(axis, "axis");
            require_finite(T.matrix(), "origin");
            require_finite(a, "axis");
            return Joint<double>::prismatic(T, a, limits);
          },
          py::arg("origin"), py::arg("axis"), py::arg("limits") = JointLimits<double>{})
      .def_property_readonly("type", &Joint<double>::type)
      .def_property_readonly("origin", [](const Joint<double>& j) { return from_pose(j.origin()); })
      .def_property_readonly("axis", [](const Joint<double>& j) { return Eigen::Vector3d(j.axis()); })
      .def_property_readonly("limits", &Joint<double>::limits)
      .def("valid", &Joint<double>::valid)
      .def("__repr__", [](const Joint<double>& j) {
        std::ostringstream s;
        s << "Joint." << (j.type() == JointType::revolute ? "revolute" : "prismatic") << "(axis=[" << j.axis().x()
          << ", " << j.axis().y() << ", " << j.axis().z() << "])";
        return s.str();
      });

  py::class_<ChainBox>(m, "Chain",
                       "A serial chain, run-time sized (what load_urdf returns): joints base to tip, then the tool "
                       "(4x4, in the last joint's frame). Joint names are kept when given (URDF chains have them).")
      .def(py::init(&make_chain), py::arg("joints"), py::arg("tool") = py::none(), py::arg("names") = py::none())
      .def("__len__", [](const ChainBox& b) { return b.chain.size(); })
      .def_property_readonly(
          "size", [](const ChainBox& b) { return b.chain.size(); }, "joint count n")
      .def_property_readonly("joints",
                             [](const ChainBox& b) {
                               const Chain& c = b.chain;
                               return c.joints();
                             })
      .def(
          "joint",
          [](const ChainBox& b, int i) {
            const Chain& c = b.chain;
            if (i < 0 || i >= c.size()) throw py::index_error("joint index out of range");
            return c.joint(i);
          },
          py::arg("i"))
      .def_property_readonly("joint_names",
                             [](const ChainBox& b) {
                               const Chain& c = b.chain;
                               return c.joint_names();
                             })
      .def(
          "joint_name",
          [](const ChainBox& b, int i) {
            const Chain& c = b.chain;
            if (i < 0 || i >= c.size()) throw py::index_error("joint index out of range");
            return c.joint_name(i);
          },
          py::arg("i"))
      .def(
          "joint_index",
          [](const ChainBox& b, const std::string& n) {
            const Chain& c = b.chain;
            return c.joint_index(n);
          },
          py::arg("name"), "index of the named joint, -1 if none")
      .def_property_readonly("tool",
                             [](const ChainBox& b) {
                               const Chain& c = b.chain;
                               return from_pose(c.tool());
                             })
      .def_property_readonly(
          "reach", [](const ChainBox& b) { return b.chain.reach(); },
          "an upper bound of the tool's distance from the base [m]")
      .def_property_readonly("has_spherical_wrist", [](const ChainBox& b) { return b.chain.has_spherical_wrist(); })
      .def_property_readonly("lower",
                             [](const ChainBox& b) {
                               const Chain& c = b.chain;
                               VecX v(c.size());
                               for (int i = 0; i < c.size(); ++i) v(i) = c.joint(i).limits().lower;
                               return v;
                             })
      .def_property_readonly("upper",
                             [](const ChainBox& b) {
                               const Chain& c = b.chain;
                               VecX v(c.size());
                               for (int i = 0; i < c.size(); ++i) v(i) = c.joint(i).limits().upper;
                               return v;
                             })
      .def("valid", [](const ChainBox& b) { return b.chain.valid(); })
      .def("__repr__", [](const ChainBox& b) {
        const Chain& c = b.chain;
        std::string s = "Chain(" + std::to_string(c.size()) + " joints";
        if (c.size() > 0 && !c.joint_name(0).empty()) {
          s += ": ";
          for (int i = 0; i < c.size(); ++i) s += (i ? ", " : "") + c.joint_name(i);
        }
        return s + ")";
      });

  // ---- kinematics (kinematics.hpp): base frame, [linear; angular] rows, tool origin --------------------------------
  m.def(
      "forward_kinematics",
      [](const ChainBox& b, const py::object& q) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        return from_pose(forward_kinematics(c, x.map));
      },
      py::arg("chain"), py::arg("q"), "The tool pose in the chain's base frame (4x4) at joint values q.");
  m.def(
      "jacobian",
      [](const ChainBox& b, const py::object& q) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        return jacobian(c, x.map);  // moved into the numpy array (no copy)
      },
      py::arg("chain"), py::arg("q"),
      "The 6 x n geometric Jacobian [linear; angular] at the tool origin, in the base frame.");
  m.def(
      "tool_twist",
      [](const ChainBox& b, const py::object& q, const py::object& qdot) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        const auto v = view_vector(qdot, "qdot", c.size());
        return Eigen::Matrix<double, 6, 1>(tool_twist(c, x.map, v.map));
      },
      py::arg("chain"), py::arg("q"), py::arg("qdot"), "J(q) qdot: the tool twist [v; w] in the base frame.");
  m.def(
      "jacobian_dot_times_qdot",
      [](const ChainBox& b, const py::object& q, const py::object& qdot) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        const auto v = view_vector(qdot, "qdot", c.size());
        return Eigen::Matrix<double, 6, 1>(jacobian_dot_times_qdot(c, x.map, v.map));
      },
      py::arg("chain"), py::arg("q"), py::arg("qdot"),
      "Jdot(q, qdot) qdot: the tool acceleration at qddot = 0 (base frame, tool origin).");
  m.def(
      "jacobian_derivative",
      [](const ChainBox& b, const py::object& q, const py::object& qdot) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        const auto v = view_vector(qdot, "qdot", c.size());
        return jacobian_derivative(c, x.map, v.map);
      },
      py::arg("chain"), py::arg("q"), py::arg("qdot"), "dJ/dt (6 x n) along qdot.");
  m.def(
      "tool_acceleration",
      [](const ChainBox& b, const py::object& q, const py::object& qdot, const py::object& qddot) {
        const Chain& c = b.chain;
        const auto x = view_vector(q, "q", c.size());
        const auto v = view_vector(qdot, "qdot", c.size());
        const auto a = view_vector(qddot, "qddot", c.size());
        return Eigen::Matrix<double, 6, 1>(tool_acceleration(c, x.map, v.map, a.map));
      },
      py::arg("chain"), py::arg("q"), py::arg("qdot"), py::arg("qddot"), "J qddot + Jdot qdot (base frame).");

  // Batches: N states as N x n arrays, looped in C++ with the GIL released.
  m.def(
      "forward_kinematics_batch",
      [](const ChainBox& b, const py::object& q) {
        const Chain& c = b.chain;
        const MatX Q = to_matrix(q, "q", -1, c.size());
        const Eigen::Index N = Q.rows();
        py::array_t<double> out({static_cast<py::ssize_t>(N), py::ssize_t(4), py::ssize_t(4)});
        double* o = out.mutable_data();
        {
          py::gil_scoped_release release;
          VecX x(c.size());
          for (Eigen::Index k = 0; k < N; ++k) {
            x = Q.row(k).transpose();
            const Eigen::Matrix4d M = forward_kinematics(c, x).matrix();
            for (int r = 0; r < 4; ++r)
              for (int cc = 0; cc < 4; ++cc) o[k * 16 + r * 4 + cc] = M(r, cc);
          }
        }
        return out;
      },
      py::arg("chain"), py::arg("q"), "forward_kinematics of each row of q (N x n): an N x 4 x 4 array.");
  m.def(
      "jacobian_batch",
      [](const ChainBox& b, const py::object& q) {
        const Chain& c = b.chain;
        const MatX Q = to_matrix(q, "q", -1, c.size());
        const Eigen::Index N = Q.rows(), n = c.size();
        py::array_t<double> out({static_cast<py::ssize_t>(N), py::ssize_t(6), static_cast<py::ssize_t>(n)});
        double* o = out.mutable_data();
        {
          py::gil_scoped_release release;
          VecX x(n);
          JacobianMatrix<double, Eigen::Dynamic> J(6, n);
          for (Eigen::Index k = 0; k < N; ++k) {
            x = Q.row(k).transpose();
            J = jacobian(c, x);
            for (int r = 0; r < 6; ++r)
              for (Eigen::Index cc = 0; cc < n; ++cc) o[(k * 6 + r) * n + cc] = J(r, cc);
          }
        }
        return out;
      },
      py::arg("chain"), py::arg("q"), "jacobian of each row of q (N x n): an N x 6 x n array.");

  // ---- URDF (urdf.hpp) ---------------------------------------------------------------------------------------------
  py::register_exception<UrdfError>(m, "UrdfError", PyExc_ValueError);

  py::class_<ArmLinks>(m, "ArmLinks", "One arm of a cell: its base link, its tip link and tip_T_tool (4x4).")
      .def(py::init([](std::string base, std::string tip, const py::object& tool_offset) {
             ArmLinks a;
             a.base = std::move(base);
             a.tip = std::move(tip);
             if (!tool_offset.is_none()) a.tool_offset = to_pose(tool_offset, "tool_offset");
             return a;
           }),
           py::arg("base"), py::arg("tip"), py::arg("tool_offset") = py::none())
      .def_readwrite("base", &ArmLinks::base)
      .def_readwrite("tip", &ArmLinks::tip)
      .def_property_readonly("tool_offset", [](const ArmLinks& a) { return read_only(from_pose(a.tool_offset)); })
      .def("__repr__", [](const ArmLinks& a) { return "ArmLinks(base='" + a.base + "', tip='" + a.tip + "')"; });

  m.def(
      "load_urdf",
      [](const py::object& path, const std::string& base, const std::string& tip, const py::object& tool_offset) {
        const Pose T = tool_offset.is_none() ? Pose::Identity() : to_pose(tool_offset, "tool_offset");
        return ChainBox(load_urdf(path_of(path, "path"), base, tip, T));
      },
      py::arg("path"), py::arg("base_link"), py::arg("tip_link"), py::arg("tool_offset") = py::none(),
      "The chain from base_link to tip_link of a URDF file (raises coopkin.UrdfError naming the element and why).");
  m.def(
      "load_urdf_string",
      [](const std::string& xml, const std::string& base, const std::string& tip, const std::string& where,
         const py::object& tool_offset) {
        const Pose T = tool_offset.is_none() ? Pose::Identity() : to_pose(tool_offset, "tool_offset");
        return ChainBox(load_urdf_string(xml, base, tip, where, T));
      },
      py::arg("xml"), py::arg("base_link"), py::arg("tip_link"), py::arg("where") = "URDF string",
      py::arg("tool_offset") = py::none(), "load_urdf from a string.");

  py::class_<UrdfModel>(m, "UrdfModel",
                        "A whole URDF description: take any chain between two links, the fixed transform between "
                        "two links, or the pair of a two-arm cell.")
      .def_property_readonly("name", &UrdfModel::name)
      .def_property_readonly("source", &UrdfModel::source)
      .def_property_readonly("root_link", &UrdfModel::root_link)
      .def("has_link", &UrdfModel::has_link, py::arg("link"))
      .def_property_readonly("link_names", &UrdfModel::link_names)
      .def(
          "chain",
          [](const UrdfModel& u, const std::string& base, const std::string& tip, const py::object& tool_offset) {
            const Pose T = tool_offset.is_none() ? Pose::Identity() : to_pose(tool_offset, "tool_offset");
            return ChainBox(u.chain(base, tip, T));
          },
          py::arg("base_link"), py::arg("tip_link"), py::arg("tool_offset") = py::none())
      .def(
          "fixed_transform",
          [](const UrdfModel& u, const std::string& from, const std::string& to) {
            return from_pose(u.fixed_transform(from, to));
          },
          py::arg("from_link"), py::arg("to_link"), "from_T_to (4x4) across fixed joints only.")
      .def(
          "pair",
          [](const UrdfModel& u, const py::object& master, const py::object& slave) {
            return PairBox(u.pair(arm_links(master, "master"), arm_links(slave, "slave")));
          },
          py::arg("master"), py::arg("slave"),
          "The master/slave pair: both chains and the slave base O2_T_O1 read from the description. master and "
          "slave are ArmLinks or (base, tip[, tool_offset]) tuples.")
      .def("__repr__",
           [](const UrdfModel& u) { return "UrdfModel('" + u.name() + "', root '" + u.root_link() + "')"; });
  m.def(
      "load_urdf_model", [](const py::object& path) { return load_urdf_model(path_of(path, "path")); }, py::arg("path"),
      "A whole URDF file as a UrdfModel (raises coopkin.UrdfError naming the element and why).");
  m.def("load_urdf_model_string", &load_urdf_model_string, py::arg("xml"), py::arg("where") = "URDF string",
        "A whole URDF description from a string.");

  // ---- pairs, states, grasps ---------------------------------------------------------------------------------------
  py::class_<PairBox>(m, "CooperativePair",
                      "Master chain (base O2), slave chain (base O1) and the slave base O2_T_O1 (4x4, in O2).")
      .def(py::init([](const ChainBox& master_box, const ChainBox& slave_box, const py::object& slave_base) {
             const Chain& master = master_box.chain;
             const Chain& slave = slave_box.chain;
             const Pose T = to_pose(slave_base, "slave_base");
             require_finite(T.matrix(), "slave_base");
             if (slave.size() < 6)
               throw py::value_error("CooperativePair: the slave needs at least 6 joints (it has " +
                                     std::to_string(slave.size()) + ")");
             Pair p(master, slave, T);
             if (!p.valid())
               throw py::value_error(
                   "CooperativePair: not a valid pair (a chain is not valid, or slave_base is not a "
                   "rigid transform)");
             return PairBox(std::move(p));
           }),
           py::arg("master"), py::arg("slave"), py::arg("slave_base"))
      .def_property_readonly("master", [](const PairBox& b) { return ChainBox(b.pair.master()); })
      .def_property_readonly("slave", [](const PairBox& b) { return ChainBox(b.pair.slave()); })
      .def_property_readonly("slave_base", [](const PairBox& b) { return from_pose(b.pair.slave_base()); })
      .def("valid", [](const PairBox& b) { return b.pair.valid(); })
      .def("__repr__", [](const PairBox& b) {
        const Pair& p = b.pair;
        return "CooperativePair(master " + std::to_string(p.master().size()) + " joints, slave " +
               std::to_string(p.slave().size()) + " joints)";
      });

  py::class_<State>(m, "ArmState", "One arm's joint positions, velocities and accelerations (zeros when omitted).")
      .def(py::init([](const py::object& q, const py::object& qdot, const py::object& qddot) {
             return make_state(-1, q, qdot, qddot);
           }),
           py::arg("q"), py::arg("qdot") = py::none(), py::arg("qddot") = py::none())
      .def_property(
          "q", [](const State& s) { return read_only_copy(s.q); },
          [](State& s, const py::object& v) { s.q = to_vector(v, "q", s.size()); })
      .def_property(
          "qdot", [](const State& s) { return read_only_copy(s.qdot); },
          [](State& s, const py::object& v) { s.qdot = to_vector(v, "qdot", s.size()); })
      .def_property(
          "qddot", [](const State& s) { return read_only_copy(s.qddot); },
          [](State& s, const py::object& v) { s.qddot = to_vector(v, "qddot", s.size()); })
      .def("__len__", &State::size)
      .def("finite", &State::finite)
      .def("__repr__", [](const State& s) {
        return "ArmState(q=" + vec_str(s.q) + ", qdot=" + vec_str(s.qdot) + ", qddot=" + vec_str(s.qddot) + ")";
      });

  py::class_<Grasp<double>>(m, "Grasp",
                            "The relative motion of the slave tool T1 in the master tool T2 (eq 7): r and its "
                            "rates [m] in T2, the spin theta [rad] about spin_axis, and rotation_offset.")
      .def(py::init(
               [](const py::object& r, double theta, const py::object& rotation_offset, const py::object& spin_axis) {
                 Grasp<double> g;
                 if (!r.is_none()) g.r = to_fixed_vector<3>(r, "r");
                 g.theta = theta;
                 if (!rotation_offset.is_none()) g.rotation_offset = to_matrix3(rotation_offset, "rotation_offset");
                 if (!spin_axis.is_none()) g.spin_axis = to_fixed_vector<3>(spin_axis, "spin_axis");
                 return g;
               }),
           py::arg("r") = py::none(), py::arg("theta") = 0.0, py::arg("rotation_offset") = py::none(),
           py::arg("spin_axis") = py::none())
      .def_property(
          "r", [](const Grasp<double>& g) { return read_only_copy(Eigen::Vector3d(g.r)); },
          [](Grasp<double>& g, const py::object& v) { g.r = to_fixed_vector<3>(v, "r"); })
      .def_property(
          "r_dot", [](const Grasp<double>& g) { return read_only_copy(Eigen::Vector3d(g.r_dot)); },
          [](Grasp<double>& g, const py::object& v) { g.r_dot = to_fixed_vector<3>(v, "r_dot"); })
      .def_property(
          "r_ddot", [](const Grasp<double>& g) { return read_only_copy(Eigen::Vector3d(g.r_ddot)); },
          [](Grasp<double>& g, const py::object& v) { g.r_ddot = to_fixed_vector<3>(v, "r_ddot"); })
      .def_readwrite("theta", &Grasp<double>::theta)
      .def_readwrite("theta_dot", &Grasp<double>::theta_dot)
      .def_readwrite("theta_ddot", &Grasp<double>::theta_ddot)
      .def_property(
          "rotation_offset", [](const Grasp<double>& g) { return read_only_copy(Eigen::Matrix3d(g.rotation_offset)); },
          [](Grasp<double>& g, const py::object& v) { g.rotation_offset = to_matrix3(v, "rotation_offset"); })
      .def_property(
          "spin_axis", [](const Grasp<double>& g) { return read_only_copy(Eigen::Vector3d(g.spin_axis)); },
          [](Grasp<double>& g, const py::object& v) { g.spin_axis = to_fixed_vector<3>(v, "spin_axis"); })
      .def(
          "rotation", [](const Grasp<double>& g) { return Eigen::Matrix3d(g.rotation()); }, "T2_R_T1")
      .def(
          "pose", [](const Grasp<double>& g) { return from_pose(g.pose()); }, "T2_T_T1 (4x4)")
      .def("valid", &Grasp<double>::valid)
      .def("finite", &Grasp<double>::finite)
      .def("__repr__", [](const Grasp<double>& g) {
        std::ostringstream s;
        s.precision(6);
        s << "Grasp(r=[" << g.r.x() << ", " << g.r.y() << ", " << g.r.z() << "], theta=" << g.theta
          << ", theta_dot=" << g.theta_dot << ")";
        return s.str();
      });
  m.def(
      "closing_grasp",
      [](const PairBox& b, const State& master, const State& slave) {
        check_pair_states(b.pair, master, slave);
        return closing_grasp(b.pair, master, slave);
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"),
      "The grasp that the two arms hold at these positions (r, rotation_offset from the tools; rates zero).");
  m.def(
      "grasp_from_tool_poses",
      [](const py::object& T2, const py::object& T1, const py::object& spin_axis) {
        const Eigen::Vector3d a = spin_axis.is_none() ? Eigen::Vector3d::UnitZ()
                                                      : Eigen::Vector3d(to_fixed_vector<3>(spin_axis, "spin_axis"));
        return grasp_from_tool_poses(to_pose(T2, "ref_T_T2"), to_pose(T1, "ref_T_T1"), a);
      },
      py::arg("ref_T_T2"), py::arg("ref_T_T1"), py::arg("spin_axis") = py::none(),
      "The grasp of two tool poses given in one reference frame.");
  m.def(
      "make_pose",
      [](const py::object& xyz, const py::object& rpy) {
        const Eigen::Vector3d p = to_fixed_vector<3>(xyz, "xyz"), a = to_fixed_vector<3>(rpy, "rpy");
        require_finite(p, "xyz");
        require_finite(a, "rpy");
        return from_pose(make_pose<double>(p, a));
      },
      py::arg("xyz"), py::arg("rpy"), "A 4x4 pose from a URDF-style origin (xyz [m], roll-pitch-yaw [rad]).");
}

void check_pair_states(const Pair& p, const State& master, const State& slave) {
  if (!master.has_size(p.master().size()))
    throw py::value_error("argument 'master': an ArmState of " + std::to_string(p.master().size()) +
                          " joints (the master chain's), got " + std::to_string(master.size()));
  if (!slave.has_size(p.slave().size()))
    throw py::value_error("argument 'slave': an ArmState of " + std::to_string(p.slave().size()) +
                          " joints (the slave chain's), got " + std::to_string(slave.size()));
}

}  // namespace coopkin_py
