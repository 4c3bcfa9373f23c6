// SPDX-License-Identifier: BSD-3-Clause
// The Python module coopkin._coopkin (imported by the package coopkin, python/coopkin/__init__.py): the library's
// run-time-sized (Eigen::Dynamic) double API. docs/python.md maps the C++ names, frames and errors.
#include <coopkin/config.hpp>

#include "module.hpp"

PYBIND11_MODULE(_coopkin, m) {
  m.doc() = "coopkin: kinematics of two cooperating arms (master/slave and symmetric), loaded from URDF";
  m.attr("__version__") = std::to_string(COOPKIN_VERSION_MAJOR) + "." + std::to_string(COOPKIN_VERSION_MINOR) + "." +
                          std::to_string(COOPKIN_VERSION_PATCH);
  coopkin_py::bind_model(m);
  coopkin_py::bind_tools(m);
  coopkin_py::bind_solve(m);
}
