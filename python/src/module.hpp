// SPDX-License-Identifier: BSD-3-Clause
#pragma once

// The Python module's parts (one translation unit each, so that they build in parallel).

#include <memory>
#include <utility>

#include <coopkin/solvers.hpp>

#include "convert.hpp"

namespace coopkin_py {

/// Python's Chain: a run-time-sized chain and its solver objects, built on first use (the one-time setup after
/// which rmrc_step and inverse_kinematics allocate nothing in C++).
struct ChainBox {
  coopkin::ChainXd chain;
  explicit ChainBox(coopkin::ChainXd c) : chain(std::move(c)) {}
  coopkin::RmrcSolver<double, Eigen::Dynamic>& rmrc() {
    if (!rmrc_) rmrc_ = std::make_unique<coopkin::RmrcSolver<double, Eigen::Dynamic>>(chain);
    return *rmrc_;
  }
  coopkin::IkSolver<double, Eigen::Dynamic>& ik() {
    if (!ik_) ik_ = std::make_unique<coopkin::IkSolver<double, Eigen::Dynamic>>(chain);
    return *ik_;
  }

 private:
  std::unique_ptr<coopkin::RmrcSolver<double, Eigen::Dynamic>> rmrc_;
  std::unique_ptr<coopkin::IkSolver<double, Eigen::Dynamic>> ik_;
};

using PairXd = coopkin::CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic>;

/// Python's CooperativePair: the pair and its solver objects, built on first use (after which slave_rates,
/// slave_velocity, slave_acceleration and dual_task_rates allocate nothing in C++ but their results' arrays).
struct PairBox {
  PairXd pair;
  explicit PairBox(PairXd p) : pair(std::move(p)) {}
  coopkin::SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic>& slave() {
    if (!slave_) slave_ = std::make_unique<coopkin::SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic>>(pair);
    return *slave_;
  }
  coopkin::DualTaskSolver<double, Eigen::Dynamic, Eigen::Dynamic>& dual() {
    if (!dual_) dual_ = std::make_unique<coopkin::DualTaskSolver<double, Eigen::Dynamic, Eigen::Dynamic>>(pair);
    return *dual_;
  }

 private:
  std::unique_ptr<coopkin::SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic>> slave_;
  std::unique_ptr<coopkin::DualTaskSolver<double, Eigen::Dynamic, Eigen::Dynamic>> dual_;
};

void bind_model(py::module_& m);  // bind_model.cpp: statuses, chains, kinematics, URDF, pairs, states, grasps
void bind_solve(py::module_& m);  // bind_solve.cpp: the master/slave and symmetric solves, time scaling, batches
void bind_tools(py::module_& m);  // bind_tools.cpp: IK, RMRC, PowerCube, screw, misalignment, marker fitting

/// ValueError unless q has the chain's joint count.
void check_chain_q(const coopkin::ChainXd& chain, const VecX& q, const char* name);
/// ValueError unless both states have their chain's joint count.
void check_pair_states(const PairXd& p, const coopkin::ArmState<double, Eigen::Dynamic>& master,
                       const coopkin::ArmState<double, Eigen::Dynamic>& slave);
/// An ArmState of n joints (n < 0: any) from array-likes (qdot, qddot: None for zeros).
coopkin::ArmState<double, Eigen::Dynamic> make_state(Eigen::Index n, const py::object& q, const py::object& qdot,
                                                     const py::object& qddot);

}  // namespace coopkin_py
