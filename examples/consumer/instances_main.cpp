// A user's program linked against the precompiled instances (coopkin::instances): the solves and the loader come
// from the library, declared extern by the headers. Loads the installed PowerCube model twice as run-time-sized
// chains, builds the paper's cell from them, and checks slave_rates and dual_task_rates against the fixed-size cell.
#include <cstdio>
#include <exception>
#include <string>

#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>
#include <coopkin/urdf.hpp>

#if !defined(COOPKIN_EXTERN_INSTANCES) || !defined(COOPKIN_EXTERN_URDF)
#error "linking coopkin::instances (built with urdfdom) defines COOPKIN_EXTERN_INSTANCES and COOPKIN_EXTERN_URDF"
#endif

int main() {
  using namespace coopkin;
  const std::string path = std::string(COOPKIN_MODELS_DIR) + "/powercube6.urdf";
  try {
    const CooperativePair<double, 6, 6> fixed = models::powercube_cell<double>();
    const ChainXd arm = load_urdf(path, "base_link", "tool");
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> cell(arm, arm, fixed.slave_base());
    Eigen::Matrix<double, 6, 1> qm, qs, qd = Eigen::Matrix<double, 6, 1>::Constant(0.1);
    qm << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
    qs << 0.329947, 1.29054, -0.588701, -0.487702, -0.763439, 0.365961;
    const ArmState<double, 6> m6(qm, qd), s6(qs);
    const ArmState<double, Eigen::Dynamic> m(qm, qd), s(qs, Eigen::VectorXd::Zero(6));
    const Grasp<double> grasp = closing_grasp(cell, m, s);
    const auto dynamic = slave_rates(cell, m, s, grasp);
    const auto reference = slave_rates(fixed, m6, s6, grasp);
    const double rates_err = (dynamic.qdot - reference.qdot).cwiseAbs().maxCoeff();
    DualTaskOptions<double> options;
    options.alignment = grasp.rotation().transpose();
    DualTaskMotion<double> command = dual_task_motion(cell, m, s, options);
    command.absolute.twist << 0.01, 0, 0, 0, 0, 0.05;
    const auto both = dual_task_rates(cell, m, s, command, options);
    const auto both_ref = dual_task_rates(fixed, m6, s6, command, options);
    const double dual_err = (both.slave.qdot - both_ref.slave.qdot).cwiseAbs().maxCoeff();
    std::printf("consumer_instances: slave_rates %s (Dynamic - fixed %.1e), dual_task_rates %s (%.1e)\n",
                to_string(dynamic.status), rates_err, to_string(both.status), dual_err);
    return dynamic.ok() && both.ok() && rates_err < 1e-12 && dual_err < 1e-12 ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("consumer_instances: %s\n", e.what());
    return 1;
  }
}
