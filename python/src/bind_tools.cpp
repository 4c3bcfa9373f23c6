// SPDX-License-Identifier: BSD-3-Clause
// Single-chain tools and the bolt-nut pieces of the Python module: IK, the RMRC step and loop (eqs 14-15), the
// PowerCube model and its closed-form IK, the pitch-matched screw coupling and feed profile (eqs 16-18), the axis
// misalignment (eqs 19-20) and marker fitting.
#include <sstream>

#include <coopkin/alignment.hpp>
#include <coopkin/feedback.hpp>
#include <coopkin/fixed.hpp>
#include <coopkin/ik.hpp>
#include <coopkin/models/powercube.hpp>
#include <coopkin/models/powercube_ik.hpp>
#include <coopkin/rmrc.hpp>
#include <coopkin/screw.hpp>

#include "convert.hpp"
#include "module.hpp"

namespace coopkin_py {

using namespace coopkin;
using namespace coopkin::models;
constexpr int D = Eigen::Dynamic;

namespace {

Chain<double, 6> powercube_arm_of(const ChainBox& b) {
  Chain<double, 6> arm;
  if (!to_fixed<6>(b.chain, arm))
    throw py::value_error("argument 'arm' must be a 6-joint chain (the PowerCube arm), got " +
                          std::to_string(b.chain.size()) + " joints");
  return arm;
}

using RmrcLoop = RmrcLoopResult<double, D, 64>;

}  // namespace

void bind_tools(py::module_& m) {
  // ---- inverse kinematics (ik.hpp) ---------------------------------------------------------------------------------
  using IO = IkOptions<double>;
  py::class_<IO> io(m, "IkOptions",
                    "Bounds and tolerances of inverse_kinematics: iterations per run, restarts, the total, position "
                    "[m] and rotation [rad] tolerances, the initial damping, the step bound [rad], limits.");
  kwargs_init(io, "IkOptions");
  io.def_readwrite("max_iterations", &IO::max_iterations)
      .def_readwrite("max_restarts", &IO::max_restarts)
      .def_readwrite("max_total_iterations", &IO::max_total_iterations)
      .def_readwrite("position_tolerance", &IO::position_tolerance)
      .def_readwrite("rotation_tolerance", &IO::rotation_tolerance)
      .def_readwrite("initial_damping", &IO::initial_damping)
      .def_readwrite("max_step", &IO::max_step)
      .def_readwrite("respect_limits", &IO::respect_limits)
      .def_readwrite("position_only", &IO::position_only)
      .def("valid", &IO::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "IkOptions",
                          {"max_iterations", "max_restarts", "max_total_iterations", "position_tolerance",
                           "rotation_tolerance", "initial_damping", "max_step", "respect_limits", "position_only"});
      });
  using IR = IkResult<double, D>;
  py::class_<IR>(m, "IkResult", "inverse_kinematics: joint values, the residual [position; rotation] and flags.")
      .def_readonly("status", &IR::status)
      .def_readonly("q", &IR::q)
      .def_property_readonly("residual", [](const IR& r) { return Vector6<double>(r.residual); })
      .def_readonly("limits", &IR::limits)
      .def_readonly("at_limit", &IR::at_limit)
      .def_readonly("diagnostics", &IR::diagnostics)
      .def_property_readonly("ok", &IR::ok)
      .def("__repr__", [](const IR& r) {
        return std::string("IkResult(status=") + to_string(r.status) + ", ok=" + (r.ok() ? "True" : "False") +
               ", q=" + vec_str(r.q) + ", iterations=" + std::to_string(r.diagnostics.iterations) + ")";
      });
  m.def(
      "inverse_kinematics",
      [](ChainBox& b, const py::object& seed, const py::object& target, const py::object& options,
         const py::kwargs& kw) {
        const auto s = view_vector(seed, "seed", b.chain.size());
        const Pose T = to_pose(target, "target");
        const IO o = options_from<IO>(options, kw, "IkOptions");
        return IR(b.ik().solve(s.map, T, o));
      },
      py::arg("chain"), py::arg("seed"), py::arg("target"), py::arg("options") = py::none(),
      "Joint values that put the tool at target (4x4, base frame), from seed; bounded restarts. The status is "
      "returned, never raised.");

  // ---- RMRC (rmrc.hpp, eqs 14-15) ----------------------------------------------------------------------------------
  using RO = RmrcOptions<double>;
  py::class_<RO> ro(m, "RmrcOptions",
                    "RMRC step: damping, gain, the per-joint step bound [rad or m], the control period [s] (0: "
                    "no speed bound), clamping to the position limits.");
  kwargs_init(ro, "RmrcOptions");
  ro.def_readwrite("damping", &RO::damping)
      .def_readwrite("gain", &RO::gain)
      .def_readwrite("max_joint_step", &RO::max_joint_step)
      .def_readwrite("period", &RO::period)
      .def_readwrite("clamp_to_limits", &RO::clamp_to_limits)
      .def("valid", &RO::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "RmrcOptions", {"damping", "gain", "max_joint_step", "period", "clamp_to_limits"});
      });
  using RS = RmrcStepResult<double, D>;
  py::class_<RS>(m, "RmrcStepResult", "rmrc_step: the increment dq, the next joint values, flags and the step scale.")
      .def_readonly("status", &RS::status)
      .def_readonly("dq", &RS::dq)
      .def_readonly("q_next", &RS::q_next)
      .def_readonly("limits", &RS::limits)
      .def_readonly("diagnostics", &RS::diagnostics)
      .def_readonly("step_scale", &RS::step_scale)
      .def_property_readonly("ok", &RS::ok)
      .def("__repr__", [](const RS& r) {
        return std::string("RmrcStepResult(status=") + to_string(r.status) + ", ok=" + (r.ok() ? "True" : "False") +
               ", dq=" + vec_str(r.dq) + ")";
      });
  m.def(
      "rmrc_step",
      [](ChainBox& b, const py::object& q, const py::object& error, const py::object& options, const py::kwargs& kw) {
        const auto x = view_vector(q, "q", b.chain.size());
        const Vector6<double> e = to_fixed_vector<6>(error, "error");
        const RO o = options_from<RO>(options, kw, "RmrcOptions");
        return RS(b.rmrc().step(x.map, e, o));
      },
      py::arg("chain"), py::arg("q"), py::arg("error"), py::arg("options") = py::none(),
      "One resolved-motion-rate step (eqs 14-15): dq = gain J^+ error, bounded; error = [dp; dphi] in the base "
      "frame (m, rad).");
  using LO = RmrcLoopOptions<double>;
  py::class_<LO> lo(m, "RmrcLoopOptions", "rmrc_loop: the step options, the iteration bound and the tolerances.");
  kwargs_init(lo, "RmrcLoopOptions");
  lo.def_readwrite("step", &LO::step)
      .def_readwrite("max_iterations", &LO::max_iterations)
      .def_readwrite("position_tolerance", &LO::position_tolerance)
      .def_readwrite("rotation_tolerance", &LO::rotation_tolerance)
      .def("valid", &LO::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "RmrcLoopOptions", {"step", "max_iterations", "position_tolerance", "rotation_tolerance"});
      });
  py::class_<RmrcLoop>(m, "RmrcLoopResult", "rmrc_loop: the final joint values and the measured error history.")
      .def_readonly("status", &RmrcLoop::status)
      .def_readonly("q", &RmrcLoop::q)
      .def_readonly("diagnostics", &RmrcLoop::diagnostics)
      .def_readonly("count", &RmrcLoop::count, "entries in history (at most 64: the first measurements)")
      .def_property_readonly(
          "history",
          [](const RmrcLoop& r) {
            py::array_t<double> h({static_cast<py::ssize_t>(r.count), py::ssize_t(2)});
            auto a = h.mutable_unchecked<2>();
            for (int k = 0; k < r.count; ++k) {
              a(k, 0) = r.history[static_cast<std::size_t>(k)].position_error;
              a(k, 1) = r.history[static_cast<std::size_t>(k)].rotation_error;
            }
            return h;
          },
          "count x 2: the position [m] and rotation [rad] error of each measurement")
      .def_property_readonly("ok", &RmrcLoop::ok)
      .def("__repr__", [](const RmrcLoop& r) {
        return std::string("RmrcLoopResult(status=") + to_string(r.status) + ", q=" + vec_str(r.q) +
               ", steps=" + std::to_string(r.diagnostics.iterations) + ", history=" + std::to_string(r.count) +
               " entries)";
      });
  m.def(
      "rmrc_loop",
      [](ChainBox& b, const py::object& q0, const py::function& measure, const py::object& options,
         const py::kwargs& kw) {
        const VecX x0 = to_vector(q0, "q0", b.chain.size());
        const LO o = options_from<LO>(options, kw, "RmrcLoopOptions");
        std::exception_ptr failure;
        auto meas = [&](const VecX& q) -> Vector6<double> {
          if (failure) return Vector6<double>::Constant(std::numeric_limits<double>::quiet_NaN());
          try {
            return to_fixed_vector<6>(measure(q), "measure(q)");
          } catch (...) {
            failure = std::current_exception();
            return Vector6<double>::Constant(std::numeric_limits<double>::quiet_NaN());
          }
        };
        RmrcLoop r = rmrc_loop(b.chain, x0, meas, o);
        if (failure) std::rethrow_exception(failure);
        return r;
      },
      py::arg("chain"), py::arg("q0"), py::arg("measure"), py::arg("options") = py::none(),
      "Closed-loop RMRC: measure(q) returns the 6-vector error [dp; dphi] (base frame) at q; steps until it is "
      "within the tolerances or max_iterations. An exception raised by measure ends the loop and is raised again.");

  // ---- the PowerCube model (models/) -------------------------------------------------------------------------------
  m.def(
      "powercube_arm",
      [] {
        const Chain<double, 6> c = powercube6<double>();
        return ChainBox(ChainXd(std::vector<Joint<double>>(c.joints().begin(), c.joints().end()), c.tool()));
      },
      "The 6-DOF PowerCube arm of the paper (run-time sized).");
  m.def(
      "powercube_cell",
      [] {
        const auto cell = powercube_cell<double>();
        auto dyn = [](const Chain<double, 6>& c) {
          return ChainXd(std::vector<Joint<double>>(c.joints().begin(), c.joints().end()), c.tool());
        };
        return PairBox(PairXd(dyn(cell.master()), dyn(cell.slave()), cell.slave_base()));
      },
      "The paper's two-arm PowerCube cell as a pair (master, slave, slave base).");
  using PS = PowerCubeIkSolution<double>;
  py::class_<PS>(m, "PowerCubeIkSolution", "One closed-form branch: joint values and its flags.")
      .def_property_readonly("q", [](const PS& s) { return Vector6<double>(s.q); })
      .def_readonly("branch", &PS::branch)
      .def_readonly("within_limits", &PS::within_limits)
      .def_readonly("wrist_singular", &PS::wrist_singular)
      .def("__repr__", [](const PS& p) {
        return "PowerCubeIkSolution(q=" + vec_str(p.q) + ", branch=" + std::to_string(int(p.branch)) +
               ", within_limits=" + (p.within_limits ? "True" : "False") + ")";
      });
  using PR = PowerCubeIkResult<double>;
  py::class_<PR>(m, "PowerCubeIkResult", "powercube_ik_all: every closed-form solution (up to 8).")
      .def_readonly("status", &PR::status)
      .def_property_readonly("ok", [](const PR& r) { return usable(r.status); })
      .def_readonly("count", &PR::count)
      .def_property_readonly("solutions",
                             [](const PR& r) {
                               py::list l;
                               for (int k = 0; k < r.count; ++k) l.append(r.solutions[static_cast<std::size_t>(k)]);
                               return l;
                             })
      .def("__repr__", [](const PR& r) {
        return std::string("PowerCubeIkResult(status=") + to_string(r.status) + ", count=" + std::to_string(r.count) +
               ")";
      });
  m.def(
      "powercube_ik_all",
      [](const ChainBox& arm, const py::object& target, const py::object& q_reference) {
        const Vector6<double> ref =
            q_reference.is_none() ? Vector6<double>::Zero() : to_fixed_vector<6>(q_reference, "q_reference");
        return powercube_ik_all(powercube_arm_of(arm), to_pose(target, "target"), ref);
      },
      py::arg("arm"), py::arg("target"), py::arg("q_reference") = py::none(),
      "All closed-form IK solutions of a PowerCube arm for a tool pose (4x4, base frame).");
  m.def(
      "powercube_ik_nearest",
      [](const ChainBox& arm, const py::object& target, const py::object& q_reference) {
        const IkResult<double, 6> r = powercube_ik_nearest(powercube_arm_of(arm), to_pose(target, "target"),
                                                           to_fixed_vector<6>(q_reference, "q_reference"));
        IR out;
        out.status = r.status;
        out.q = r.q;
        out.residual = r.residual;
        out.diagnostics = r.diagnostics;
        out.limits.reset(6);
        out.at_limit.reset(6);
        for (int i = 0; i < 6; ++i) {
          out.limits.set(i, r.limits[i]);
          out.at_limit.set(i, r.at_limit[i]);
        }
        return out;
      },
      py::arg("arm"), py::arg("target"), py::arg("q_reference"),
      "The closed-form solution nearest q_reference inside the limits (an IkResult).");

  // ---- screw coupling (screw.hpp, eqs 16-18) -----------------------------------------------------------------------
  py::enum_<Handedness>(m, "Handedness").value("right", Handedness::right).value("left", Handedness::left);
  using SC = ScrewCoupling<double>;
  py::class_<SC>(m, "ScrewCoupling",
                 "Pitch-matched coupling of the nut's spin to the bolt's feed: pitch [m per turn], thread hand.")
      .def(py::init<double, Handedness>(), py::arg("pitch"), py::arg("hand") = Handedness::right)
      .def("valid", &SC::valid)
      .def_property_readonly("status", &SC::status)
      .def_property_readonly("pitch", &SC::pitch)
      .def_property_readonly("handedness", &SC::handedness)
      .def("spin_rate", &SC::spin_rate, py::arg("feed_speed"), "[rad/s] for a feed speed [m/s]")
      .def("feed_speed", &SC::feed_speed, py::arg("spin_rate"))
      .def("turns", &SC::turns, py::arg("feed_distance"))
      .def("feed_distance", &SC::feed_distance, py::arg("turns"))
      .def("theta_dot_for", &SC::theta_dot_for, py::arg("r_z_dot"), "eq 18: the spin rate for an axial rate")
      .def("__repr__", [](const SC& c) {
        std::ostringstream o;
        o << "ScrewCoupling(pitch=" << c.pitch()
          << ", hand=" << (c.handedness() == Handedness::right ? "right" : "left")
          << ", status=" << to_string(c.status()) << ")";
        return o.str();
      });
  using SF = ScrewFeedProfile<double>;
  py::class_<SF>(m, "ScrewFeedProfile",
                 "A feed of feed_distance [m] at feed_speed [m/s] with ramps of ramp_time [s], the spin coupled at "
                 "every instant (eq 18): grasp(t) is the grasp to hold at time t.")
      .def(py::init<const SC&, const Grasp<double>&, double, double, double>(), py::arg("coupling"), py::arg("start"),
           py::arg("feed_distance"), py::arg("feed_speed"), py::arg("ramp_time") = 0.0)
      .def("valid", &SF::valid)
      .def_property_readonly("status", &SF::status)
      .def_property_readonly("duration", &SF::duration)
      .def_property_readonly("peak_speed", &SF::peak_speed)
      .def_property_readonly("ramp_duration", &SF::ramp_duration)
      .def("done", &SF::done, py::arg("t"))
      .def("fed", &SF::fed, py::arg("t"))
      .def("master_feed_speed", &SF::master_feed_speed, py::arg("t"))
      .def("feed_acceleration", &SF::feed_acceleration, py::arg("t"))
      .def("grasp", &SF::grasp, py::arg("t"))
      .def_property_readonly("coupling", &SF::coupling)
      .def("__repr__", [](const SF& f) {
        std::ostringstream o;
        o << "ScrewFeedProfile(duration=" << f.duration() << ", peak_speed=" << f.peak_speed()
          << ", status=" << to_string(f.status()) << ")";
        return o.str();
      });

  // ---- axis misalignment (alignment.hpp, eqs 19-20) ----------------------------------------------------------------
  using AM = AxisMisalignmentResult<double>;
  py::class_<AM>(m, "AxisMisalignmentResult", "Offset [m] and angle [rad] between the bolt and nut axes, axial gap.")
      .def_readonly("status", &AM::status)
      .def_readonly("offset", &AM::offset)
      .def_readonly("angle", &AM::angle)
      .def_readonly("axial_gap", &AM::axial_gap)
      .def("fits", &AM::fits, py::arg("clearance"), py::arg("max_angle") = pi<double>)
      .def("__repr__", [](const AM& r) {
        std::ostringstream s;
        s << "AxisMisalignmentResult(status=" << to_string(r.status) << ", offset=" << r.offset << ", angle=" << r.angle
          << ", axial_gap=" << r.axial_gap << ")";
        return s.str();
      });
  m.def(
      "axis_misalignment",
      [](const py::object& bolt, const py::object& nut, const py::object& axis) {
        const Eigen::Vector3d a =
            axis.is_none() ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(to_fixed_vector<3>(axis, "axis_in_tool"));
        return axis_misalignment(to_pose(bolt, "bolt_tool"), to_pose(nut, "nut_tool"), a);
      },
      py::arg("bolt_tool"), py::arg("nut_tool"), py::arg("axis_in_tool") = py::none(),
      "The misalignment of two tool axes (both poses in one frame; the axis in each tool frame).");

  // ---- marker fitting (feedback.hpp) -------------------------------------------------------------------------------
  using RF = RigidFitResult<double>;
  py::class_<RF>(m, "RigidFitResult", "A rigid transform fitted to point pairs: pose (4x4), rms error [m].")
      .def_readonly("status", &RF::status)
      .def_property_readonly("pose", [](const RF& r) { return from_pose(r.pose); })
      .def_readonly("rms_error", &RF::rms_error)
      .def_readonly("points_used", &RF::points_used)
      .def_property_readonly("ok", &RF::ok)
      .def("__repr__", [](const RF& r) {
        std::ostringstream s;
        s << "RigidFitResult(status=" << to_string(r.status) << ", rms_error=" << r.rms_error
          << ", points_used=" << r.points_used << ")";
        return s.str();
      });
  m.def(
      "fit_rigid_transform",
      [](const py::object& from, const py::object& to, std::uint32_t mask, double collinear_tolerance) {
        const MatX F = to_matrix(from, "from_points", 3, -1);
        const Eigen::Index K = F.cols();
        if (K > 32)
          throw py::value_error("argument 'from_points': at most 32 points (3 x K, K <= 32), got " + std::to_string(K));
        const MatX T = to_matrix(to, "to_points", 3, K);
        Eigen::Matrix<double, 3, 32> f = Eigen::Matrix<double, 3, 32>::Zero(), t = f;
        f.leftCols(K) = F;
        t.leftCols(K) = T;
        const std::uint32_t cols = K == 32 ? 0xffffffffu : ((1u << K) - 1u);
        return fit_rigid_transform(f, t, mask & cols, collinear_tolerance);
      },
      py::arg("from_points"), py::arg("to_points"), py::arg("mask") = 0xffffffffu,
      py::arg("collinear_tolerance") = 1e-3,
      "The pose P with to = P from (least squares, 3 x K points, K <= 32; mask bit i selects point i).");
}

}  // namespace coopkin_py
