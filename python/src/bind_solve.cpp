// SPDX-License-Identifier: BSD-3-Clause
// The solve half of the Python module: the options, the master/slave solves (eqs 8-13), the time scaling, the
// symmetric formulation, and their batches. Frames as in C++: the master base O2, the slave base O1, the master tool
// T2, the slave tool T1; twists [linear; angular].
#include <sstream>

#include <coopkin/cooperation.hpp>
#include <coopkin/dual_task.hpp>
#include <coopkin/time_scaling.hpp>

#include "convert.hpp"
#include "module.hpp"

namespace coopkin_py {

using namespace coopkin;
using State = ArmState<double, Eigen::Dynamic>;
constexpr int D = Eigen::Dynamic;

namespace {

std::string flags_str(const JointFlags<D>& f) {
  if (f.none()) return "none";
  std::string s;
  for (int i = 0; i < f.size(); ++i) {
    if (!f.has(i)) continue;
    s += (s.empty() ? "" : ", ") + std::to_string(i) + ":" + to_string(f[i]);
  }
  return s;
}

VecX optional_vector(const py::object& v, const char* name, Eigen::Index n) {
  return v.is_none() ? VecX::Zero(n) : to_vector(v, name, n);
}

}  // namespace

void bind_solve(py::module_& m) {
  // ---- options -----------------------------------------------------------------------------------------------------
  py::class_<DampingOptions<double>> damping(m, "DampingOptions",
                                             "Damped least squares (damping.hpp): below damping_threshold (a "
                                             "singular value) the solve is damped up to max_damping; below "
                                             "singular_threshold it says singular.");
  kwargs_init(damping, "DampingOptions");
  damping.def_readwrite("damping_threshold", &DampingOptions<double>::damping_threshold)
      .def_readwrite("max_damping", &DampingOptions<double>::max_damping)
      .def_readwrite("singular_threshold", &DampingOptions<double>::singular_threshold)
      .def("valid", &DampingOptions<double>::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "DampingOptions", {"damping_threshold", "max_damping", "singular_threshold"});
      });

  py::enum_<NullSpaceObjective>(m, "NullSpaceObjective", "A redundant arm's secondary objective (redundancy.hpp).")
      .value("none", NullSpaceObjective::none)
      .value("joint_centering", NullSpaceObjective::joint_centering)
      .value("joint_limit_avoidance", NullSpaceObjective::joint_limit_avoidance);
  py::class_<NullSpaceOptions<double>> null_space(m, "NullSpaceOptions", "The null-space objective and its gain.");
  kwargs_init(null_space, "NullSpaceOptions");
  null_space.def_readwrite("objective", &NullSpaceOptions<double>::objective)
      .def_readwrite("gain", &NullSpaceOptions<double>::gain)
      .def("valid", &NullSpaceOptions<double>::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "NullSpaceOptions", {"objective", "gain"});
      });

  py::class_<ClosureTolerance<double>> closure(m, "ClosureTolerance",
                                               "How far the closed chain may be open for a result to be closed: "
                                               "position [m], rotation [rad]; inf turns the check off.");
  kwargs_init(closure, "ClosureTolerance");
  closure.def_readwrite("position", &ClosureTolerance<double>::position)
      .def_readwrite("rotation", &ClosureTolerance<double>::rotation)
      .def("valid", &ClosureTolerance<double>::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "ClosureTolerance", {"position", "rotation"});
      });

  using CO = CooperationOptions<double>;
  py::class_<CO> co(m, "CooperationOptions",
                    "Options of the master/slave solves (cooperation.hpp): damping, the closed-loop gains of eq 8, "
                    "limit checks with their look-ahead horizon [s], the null-space objective, the closure "
                    "tolerance.");
  kwargs_init(co, "CooperationOptions");
  co.def_readwrite("damping", &CO::damping)
      .def_readwrite("pose_gain", &CO::pose_gain)
      .def_readwrite("accel_stiffness", &CO::accel_stiffness)
      .def_readwrite("accel_damping", &CO::accel_damping)
      .def_readwrite("check_limits", &CO::check_limits)
      .def_readwrite("limit_horizon", &CO::limit_horizon)
      .def_readwrite("hold_limits", &CO::hold_limits,
                     "hold the limits as constraints (SNS): saturate joints, scale the task when no set meets it "
                     "(diagnostics.task_scale); master/slave solves only")
      .def_readwrite("null_space", &CO::null_space)
      .def_readwrite("closure_tolerance", &CO::closure_tolerance)
      .def("valid", &CO::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(o, "CooperationOptions",
                          {"damping", "pose_gain", "accel_stiffness", "accel_damping", "check_limits", "limit_horizon",
                           "hold_limits", "null_space", "closure_tolerance"});
      });

  py::class_<DualTaskWeights<double>> weights(m, "DualTaskWeights",
                                              "Task-row and arm weights of the symmetric solve (only ratios count).");
  kwargs_init(weights, "DualTaskWeights");
  weights.def_readwrite("absolute_linear", &DualTaskWeights<double>::absolute_linear)
      .def_readwrite("absolute_angular", &DualTaskWeights<double>::absolute_angular)
      .def_readwrite("relative_linear", &DualTaskWeights<double>::relative_linear)
      .def_readwrite("relative_angular", &DualTaskWeights<double>::relative_angular)
      .def_readwrite("master", &DualTaskWeights<double>::master)
      .def_readwrite("slave", &DualTaskWeights<double>::slave)
      .def("valid", &DualTaskWeights<double>::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(
            o, "DualTaskWeights",
            {"absolute_linear", "absolute_angular", "relative_linear", "relative_angular", "master", "slave"});
      });

  py::enum_<DualTaskPriority>(m, "DualTaskPriority",
                              "Which rows the symmetric solve gives way on first near a singularity (dual_task.hpp).")
      .value("weighted", DualTaskPriority::weighted)
      .value("relative_first", DualTaskPriority::relative_first);

  using DO = DualTaskOptions<double>;
  py::class_<DO, CO> dopt(m, "DualTaskOptions",
                          "CooperationOptions plus the symmetric solve's weights and the alignment C (3x3).");
  kwargs_init(dopt, "DualTaskOptions");
  dopt.def_readwrite("weights", &DO::weights)
      .def_readwrite("priority", &DO::priority)
      .def_property(
          "alignment", [](const DO& o) { return read_only_copy(Eigen::Matrix3d(o.alignment)); },
          [](DO& o, const py::object& v) { o.alignment = to_matrix3(v, "alignment"); })
      .def("valid", &DO::valid)
      .def("__repr__", [](const py::object& o) {
        return attrs_repr(
            o, "DualTaskOptions",
            {"weights", "alignment", "priority", "damping", "pose_gain", "accel_stiffness", "accel_damping",
             "check_limits", "limit_horizon", "hold_limits", "null_space", "closure_tolerance"});
      });

  // ---- results -----------------------------------------------------------------------------------------------------
  using VR = VelocityResult<double, D>;
  py::class_<VR>(m, "VelocityResult", "slave_velocity: the slave joint velocities [rad/s or m/s].")
      .def_readonly("status", &VR::status)
      .def_readonly("qdot", &VR::qdot)
      .def_readonly("limits", &VR::limits)
      .def_readonly("diagnostics", &VR::diagnostics)
      .def_readonly("closed", &VR::closed)
      .def_property_readonly("ok", &VR::ok, "usable, no limit flag, and the chain closed")
      .def("__repr__", [](const VR& r) {
        return std::string("VelocityResult(status=") + to_string(r.status) + ", ok=" + (r.ok() ? "True" : "False") +
               ", closed=" + (r.closed ? "True" : "False") + ", qdot=" + vec_str(r.qdot) +
               ", limits=" + flags_str(r.limits) + ")";
      });
  using AR = AccelerationResult<double, D>;
  py::class_<AR>(m, "AccelerationResult", "slave_acceleration: the slave joint accelerations.")
      .def_readonly("status", &AR::status)
      .def_readonly("qddot", &AR::qddot)
      .def_readonly("limits", &AR::limits)
      .def_readonly("diagnostics", &AR::diagnostics)
      .def_readonly("closed", &AR::closed)
      .def_property_readonly("ok", &AR::ok, "usable, no limit flag, and the chain closed")
      .def("__repr__", [](const AR& r) {
        return std::string("AccelerationResult(status=") + to_string(r.status) + ", ok=" + (r.ok() ? "True" : "False") +
               ", closed=" + (r.closed ? "True" : "False") + ", qddot=" + vec_str(r.qddot) +
               ", limits=" + flags_str(r.limits) + ")";
      });
  using SR = SlaveRatesResult<double, D>;
  py::class_<SR>(m, "SlaveRatesResult", "slave_rates: slave velocities and accelerations from one factorisation.")
      .def_readonly("status", &SR::status)
      .def_readonly("qdot", &SR::qdot)
      .def_readonly("qddot", &SR::qddot)
      .def_readonly("limits", &SR::limits)
      .def_readonly("diagnostics", &SR::diagnostics)
      .def_readonly("closed", &SR::closed)
      .def_property_readonly("ok", &SR::ok, "usable, no limit flag, and the chain closed")
      .def("__repr__", [](const SR& r) {
        return std::string("SlaveRatesResult(status=") + to_string(r.status) + ", ok=" + (r.ok() ? "True" : "False") +
               ", closed=" + (r.closed ? "True" : "False") + ", qdot=" + vec_str(r.qdot) +
               ", qddot=" + vec_str(r.qddot) + ", limits=" + flags_str(r.limits) + ")";
      });
  using TR = TimeScalingResult<double, D>;
  py::class_<TR>(m, "TimeScalingResult",
                 "slave_time_scaling: the feasible time scale of a nominal master motion (time_scaling.hpp).")
      .def_readonly("status", &TR::status)
      .def_readonly("qdot_nominal", &TR::qdot_nominal)
      .def_readonly("qddot_nominal", &TR::qddot_nominal)
      .def_readonly("max_scale", &TR::max_scale)
      .def_readonly("limiting_joint", &TR::limiting_joint)
      .def_readonly("limiting_kind", &TR::limiting_kind)
      .def_readonly("scale", &TR::scale)
      .def_readonly("sdot_min", &TR::sdot_min)
      .def_readonly("sdot_max", &TR::sdot_max)
      .def_readonly("feasible", &TR::feasible)
      .def_readonly("speed_feasible", &TR::speed_feasible)
      .def_readonly("diagnostics", &TR::diagnostics)
      .def_property_readonly("ok", &TR::ok)
      .def("__repr__", [](const TR& r) {
        std::ostringstream s;
        s << "TimeScalingResult(status=" << to_string(r.status) << ", ok=" << (r.ok() ? "True" : "False")
          << ", scale=" << r.scale << ", max_scale=" << r.max_scale << ", limiting_joint=" << r.limiting_joint << ")";
        return s.str();
      });

  py::class_<FrameMotion<double>>(m, "FrameMotion", "A frame's pose (4x4), twist and acceleration [linear; angular].")
      .def(py::init([](const py::object& pose, const py::object& twist, const py::object& acceleration) {
             FrameMotion<double> f;
             if (!pose.is_none()) f.pose = to_pose(pose, "pose");
             if (!twist.is_none()) f.twist = to_fixed_vector<6>(twist, "twist");
             if (!acceleration.is_none()) f.acceleration = to_fixed_vector<6>(acceleration, "acceleration");
             return f;
           }),
           py::arg("pose") = py::none(), py::arg("twist") = py::none(), py::arg("acceleration") = py::none())
      .def_property(
          "pose", [](const FrameMotion<double>& f) { return read_only(from_pose(f.pose)); },
          [](FrameMotion<double>& f, const py::object& v) { f.pose = to_pose(v, "pose"); })
      .def_property(
          "twist", [](const FrameMotion<double>& f) { return read_only_copy(Vector6<double>(f.twist)); },
          [](FrameMotion<double>& f, const py::object& v) { f.twist = to_fixed_vector<6>(v, "twist"); })
      .def_property(
          "acceleration", [](const FrameMotion<double>& f) { return read_only_copy(Vector6<double>(f.acceleration)); },
          [](FrameMotion<double>& f, const py::object& v) { f.acceleration = to_fixed_vector<6>(v, "acceleration"); });
  py::class_<DualTaskMotion<double>>(m, "DualTaskMotion",
                                     "The symmetric task: the absolute frame in O2 and the relative frame (T1 in T2, "
                                     "expressed in T2).")
      .def(py::init([](const FrameMotion<double>& a, const FrameMotion<double>& r) {
             DualTaskMotion<double> d;
             d.absolute = a;
             d.relative = r;
             return d;
           }),
           py::arg("absolute") = FrameMotion<double>{}, py::arg("relative") = FrameMotion<double>{})
      .def_readwrite("absolute", &DualTaskMotion<double>::absolute)
      .def_readwrite("relative", &DualTaskMotion<double>::relative)
      .def("__repr__", [](const DualTaskMotion<double>& d) {
        return "DualTaskMotion(absolute twist=" + vec_str(d.absolute.twist) +
               ", relative twist=" + vec_str(d.relative.twist) + ")";
      });

  using AR2 = ArmRates<double, D>;
  py::class_<AR2>(m, "ArmRates", "One arm's rates in the symmetric solve.")
      .def_readonly("qdot", &AR2::qdot)
      .def_readonly("qddot", &AR2::qddot)
      .def_readonly("limits", &AR2::limits)
      .def("__repr__", [](const AR2& a) {
        return "ArmRates(qdot=" + vec_str(a.qdot) + ", qddot=" + vec_str(a.qddot) + ", limits=" + flags_str(a.limits) +
               ")";
      });
  using DR = DualTaskRatesResult<double, D, D>;
  py::class_<DR>(m, "DualTaskRatesResult", "dual_task_rates: both arms' rates from one factorisation.")
      .def_readonly("status", &DR::status)
      .def_readonly("master", &DR::master)
      .def_readonly("slave", &DR::slave)
      .def_readonly("diagnostics", &DR::diagnostics)
      .def_readonly("aligned_angle", &DR::aligned_angle)
      .def_readonly("relative_status", &DR::relative_status)
      .def_readonly("absolute_residual_norm", &DR::absolute_residual_norm)
      .def_readonly("relative_residual_norm", &DR::relative_residual_norm)
      .def_readonly("closed", &DR::closed)
      .def_property_readonly("ok", &DR::ok)
      .def("__repr__", [](const DR& r) {
        return std::string("DualTaskRatesResult(status=") + to_string(r.status) +
               ", ok=" + (r.ok() ? "True" : "False") + ", closed=" + (r.closed ? "True" : "False") +
               ", master.qdot=" + vec_str(r.master.qdot) + ", slave.qdot=" + vec_str(r.slave.qdot) + ")";
      });
  using DS = DualTaskScalingResult<double, D, D>;
  py::class_<DS>(m, "DualTaskScalingResult", "dual_task_time_scaling: the scale both arms can follow.")
      .def_readonly("status", &DS::status)
      .def_readonly("master", &DS::master)
      .def_readonly("slave", &DS::slave)
      .def_readonly("max_scale", &DS::max_scale)
      .def_readonly("limited_by_master", &DS::limited_by_master)
      .def_readonly("scale", &DS::scale)
      .def_readonly("sdot_min", &DS::sdot_min)
      .def_readonly("sdot_max", &DS::sdot_max)
      .def_readonly("feasible", &DS::feasible)
      .def_readonly("speed_feasible", &DS::speed_feasible)
      .def_property_readonly("ok", &DS::ok)
      .def("__repr__", [](const DS& r) {
        std::ostringstream s;
        s << "DualTaskScalingResult(status=" << to_string(r.status) << ", ok=" << (r.ok() ? "True" : "False")
          << ", scale=" << r.scale << ", max_scale=" << r.max_scale << ")";
        return s.str();
      });

  // ---- master/slave (cooperation.hpp) ------------------------------------------------------------------------------
  m.def(
      "slave_velocity",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp, const py::object& z,
         const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const CO o = options_from<CO>(options, kw, "CooperationOptions");
        if (z.is_none()) return VR(b.slave().velocity(master, slave, grasp, o));
        const VecX zv = to_vector(z, "z", b.pair.slave().size());
        return VR(b.slave().velocity(master, slave, grasp, zv, o));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("grasp"), py::arg("z") = py::none(),
      py::arg("options") = py::none(),
      "Slave joint velocities that keep the grasp while the master moves (eqs 8-10), with the master's q, qdot and "
      "the slave's q. z: a redundant slave's null-space velocity. Options: a CooperationOptions or its fields as "
      "keywords. The status is returned, never raised.");
  m.def(
      "slave_acceleration",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp, const py::object& options,
         const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const CO o = options_from<CO>(options, kw, "CooperationOptions");
        return AR(b.slave().acceleration(master, slave, grasp, o));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("grasp"), py::arg("options") = py::none(),
      "Slave joint accelerations (eqs 11-13) from the master's q, qdot, qddot and the slave's q, qdot.");
  m.def(
      "slave_rates",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp, const py::object& z,
         const py::object& z_dot, const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const CO o = options_from<CO>(options, kw, "CooperationOptions");
        if (z.is_none() && z_dot.is_none()) return SR(b.slave().rates(master, slave, grasp, o));
        const Eigen::Index ns = b.pair.slave().size();
        const VecX zv = optional_vector(z, "z", ns), zdv = optional_vector(z_dot, "z_dot", ns);
        return SR(b.slave().rates(master, slave, grasp, zv, zdv, o));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("grasp"), py::arg("z") = py::none(),
      py::arg("z_dot") = py::none(), py::arg("options") = py::none(),
      "slave_velocity and slave_acceleration from one factorisation (the slave's qdot is read for the "
      "acceleration). Frames: master base O2, slave base O1; units rad, m, s.");
  m.def(
      "slave_position",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp, const py::object& options,
         const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const IkOptions<double> o = options_from<IkOptions<double>>(options, kw, "IkOptions");
        return slave_position(b.pair, master, slave, grasp, o);
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("grasp"), py::arg("options") = py::none(),
      "The slave joint positions that close the chain at the master's q (IK from the slave's q as the seed).");
  m.def(
      "slave_target",
      [](PairBox& b, const State& master, const Grasp<double>& grasp) {
        if (!master.has_size(b.pair.master().size()))
          throw py::value_error("argument 'master': an ArmState of " + std::to_string(b.pair.master().size()) +
                                " joints (the master chain's), got " + std::to_string(master.size()));
        return from_pose(slave_target(b.pair, master, grasp));
      },
      py::arg("pair"), py::arg("master"), py::arg("grasp"), "The slave tool pose O1_T_T1 the grasp asks for (4x4).");
  m.def(
      "constraint_residual",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp) {
        check_pair_states(b.pair, master, slave);
        return Vector6<double>(constraint_residual(b.pair, master, slave, grasp));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("grasp"),
      "How far the chain is open: [position; rotation] error of the slave tool against its target, in O1.");
  m.def(
      "slave_time_scaling",
      [](PairBox& b, const State& master, const State& slave, const Grasp<double>& grasp, double scale,
         const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const CO o = options_from<CO>(options, kw, "CooperationOptions");
        return slave_time_scaling(b.pair, master, slave, grasp, scale, o);
      },
      py::arg("pair"), py::arg("master_nominal"), py::arg("slave"), py::arg("grasp_nominal"), py::arg("scale"),
      py::arg("options") = py::none(),
      "The largest time scale s (master rates s qdot, s^2 qddot) the slave's limits allow, and the scale given.");

  // ---- symmetric formulation (dual_task.hpp) -----------------------------------------------------------------------
  m.def(
      "dual_task_motion",
      [](PairBox& b, const State& master, const State& slave, const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const DO o = options_from<DO>(options, kw, "DualTaskOptions");
        return dual_task_motion(b.pair, master, slave, o);
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("options") = py::none(),
      "The absolute and relative motion the arms make at these states (the forward map of the symmetric task).");
  m.def(
      "dual_task_jacobian",
      [](PairBox& b, const State& master, const State& slave, const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const DO o = options_from<DO>(options, kw, "DualTaskOptions");
        return MatX(dual_task_jacobian(b.pair, master, slave, o));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("options") = py::none(),
      "The 12 x (nm + ns) Jacobian of the absolute (O2) and relative (T2) twists.");
  m.def(
      "dual_task_rates",
      [](PairBox& b, const State& master, const State& slave, const DualTaskMotion<double>& command,
         const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const DO o = options_from<DO>(options, kw, "DualTaskOptions");
        return DR(b.dual().rates(master, slave, command, o));
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("command"), py::arg("options") = py::none(),
      "Both arms' rates for a commanded absolute and relative motion (the symmetric formulation).");
  m.def(
      "dual_task_time_scaling",
      [](PairBox& b, const State& master, const State& slave, const DualTaskMotion<double>& command, double scale,
         const py::object& options, const py::kwargs& kw) {
        check_pair_states(b.pair, master, slave);
        const DO o = options_from<DO>(options, kw, "DualTaskOptions");
        return dual_task_time_scaling(b.pair, master, slave, command, scale, o);
      },
      py::arg("pair"), py::arg("master"), py::arg("slave"), py::arg("command_nominal"), py::arg("scale"),
      py::arg("options") = py::none(), "The largest time scale of a nominal symmetric motion both arms allow.");

  // ---- batches: N ticks as N x n arrays, looped in C++ with the GIL released ---------------------------------------
  m.def(
      "slave_rates_batch",
      [](PairBox& b, const py::object& qm, const py::object& qdm, const py::object& qddm, const py::object& qs,
         const py::object& qds, const Grasp<double>& grasp, const py::object& options, const py::kwargs& kw) {
        const Eigen::Index nm = b.pair.master().size(), ns = b.pair.slave().size();
        const MatX Qm = to_matrix(qm, "master_q", -1, nm);
        const Eigen::Index N = Qm.rows();
        const MatX Qdm = to_matrix(qdm, "master_qdot", N, nm), Qddm = to_matrix(qddm, "master_qddot", N, nm);
        const MatX Qs = to_matrix(qs, "slave_q", N, ns), Qds = to_matrix(qds, "slave_qdot", N, ns);
        const CO o = options_from<CO>(options, kw, "CooperationOptions");
        const Grasp<double> grasp_copy = grasp;  // read without the GIL: a copy no other thread can change
        py::array_t<double> qdot({N, ns}), qddot({N, ns});
        py::array_t<std::uint8_t> status(N);
        py::array_t<bool> closed(N), limited(N);
        double* pv = qdot.mutable_data();
        double* pa = qddot.mutable_data();
        std::uint8_t* ps = status.mutable_data();
        bool* pc = closed.mutable_data();
        bool* pl = limited.mutable_data();
        {
          py::gil_scoped_release release;
          SlaveSolver<double, D, D> solver(b.pair);  // its own: another thread may use the pair's
          State m(nm), s(ns);
          for (Eigen::Index k = 0; k < N; ++k) {
            m.q = Qm.row(k).transpose();
            m.qdot = Qdm.row(k).transpose();
            m.qddot = Qddm.row(k).transpose();
            s.q = Qs.row(k).transpose();
            s.qdot = Qds.row(k).transpose();
            const SR& r = solver.rates(m, s, grasp_copy, o);
            for (Eigen::Index j = 0; j < ns; ++j) {
              pv[k * ns + j] = r.qdot(j);
              pa[k * ns + j] = r.qddot(j);
            }
            ps[k] = static_cast<std::uint8_t>(r.status);
            pc[k] = r.closed;
            pl[k] = r.limits.any();
          }
        }
        py::dict out;
        out["qdot"] = qdot;
        out["qddot"] = qddot;
        out["status"] = status;
        out["closed"] = closed;
        out["limited"] = limited;
        return out;
      },
      py::arg("pair"), py::arg("master_q"), py::arg("master_qdot"), py::arg("master_qddot"), py::arg("slave_q"),
      py::arg("slave_qdot"), py::arg("grasp"), py::arg("options") = py::none(),
      "slave_rates for N ticks (rows): a dict of qdot and qddot (N x ns), status (N, the Status values as uint8), "
      "closed and limited (N bools). Each row answers as slave_rates on that row's states.");
  m.def(
      "dual_task_rates_batch",
      [](PairBox& b, const py::object& qm, const py::object& qdm, const py::object& qs, const py::object& qds,
         const DualTaskMotion<double>& command, const py::object& options, const py::kwargs& kw) {
        const Eigen::Index nm = b.pair.master().size(), ns = b.pair.slave().size();
        const MatX Qm = to_matrix(qm, "master_q", -1, nm);
        const Eigen::Index N = Qm.rows();
        const MatX Qdm = to_matrix(qdm, "master_qdot", N, nm);
        const MatX Qs = to_matrix(qs, "slave_q", N, ns), Qds = to_matrix(qds, "slave_qdot", N, ns);
        const DO o = options_from<DO>(options, kw, "DualTaskOptions");
        const DualTaskMotion<double> command_copy = command;  // read without the GIL
        py::array_t<double> mqd({N, nm}), mqdd({N, nm}), sqd({N, ns}), sqdd({N, ns});
        py::array_t<std::uint8_t> status(N);
        py::array_t<bool> closed(N);
        double *a = mqd.mutable_data(), *bb = mqdd.mutable_data(), *c = sqd.mutable_data(), *d = sqdd.mutable_data();
        std::uint8_t* ps = status.mutable_data();
        bool* pc = closed.mutable_data();
        {
          py::gil_scoped_release release;
          DualTaskSolver<double, D, D> solver(b.pair);
          State m(nm), s(ns);
          for (Eigen::Index k = 0; k < N; ++k) {
            m.q = Qm.row(k).transpose();
            m.qdot = Qdm.row(k).transpose();
            s.q = Qs.row(k).transpose();
            s.qdot = Qds.row(k).transpose();
            const DR& r = solver.rates(m, s, command_copy, o);
            for (Eigen::Index j = 0; j < nm; ++j) {
              a[k * nm + j] = r.master.qdot(j);
              bb[k * nm + j] = r.master.qddot(j);
            }
            for (Eigen::Index j = 0; j < ns; ++j) {
              c[k * ns + j] = r.slave.qdot(j);
              d[k * ns + j] = r.slave.qddot(j);
            }
            ps[k] = static_cast<std::uint8_t>(r.status);
            pc[k] = r.closed;
          }
        }
        py::dict out;
        out["master_qdot"] = mqd;
        out["master_qddot"] = mqdd;
        out["slave_qdot"] = sqd;
        out["slave_qddot"] = sqdd;
        out["status"] = status;
        out["closed"] = closed;
        return out;
      },
      py::arg("pair"), py::arg("master_q"), py::arg("master_qdot"), py::arg("slave_q"), py::arg("slave_qdot"),
      py::arg("command"), py::arg("options") = py::none(),
      "dual_task_rates for N ticks (rows) with one command: a dict of master_qdot, master_qddot (N x nm), "
      "slave_qdot, slave_qddot (N x ns), status (uint8) and closed.");
}

}  // namespace coopkin_py
