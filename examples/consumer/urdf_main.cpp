// A user's program with the URDF loader: loads the installed PowerCube model (share/coopkin/models), makes it a
// fixed-size chain and checks its forward kinematics against the built-in C++ model.
#include <cstdio>
#include <exception>
#include <string>

#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>
#include <coopkin/urdf.hpp>

int main() {
  const std::string path = std::string(COOPKIN_MODELS_DIR) + "/powercube6.urdf";
  try {
    const coopkin::Chaind<6> arm = coopkin::to_fixed<6>(coopkin::load_urdf(path, "base_link", "tool"));
    const auto ref = coopkin::models::powercube6<double>();
    Eigen::Matrix<double, 6, 1> q;
    q << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
    const double err = (coopkin::forward_kinematics(arm, q).matrix() - coopkin::forward_kinematics(ref, q).matrix())
                           .cwiseAbs()
                           .maxCoeff();
    std::printf("consumer_urdf: loaded %s: %d joints, FK differs from models::powercube6 by %.1e\n", path.c_str(),
                arm.size(), err);
    return err < 1e-12 ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("consumer_urdf: %s\n", e.what());
    return 1;
  }
}
