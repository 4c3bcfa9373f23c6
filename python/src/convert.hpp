// SPDX-License-Identifier: BSD-3-Clause
#pragma once

// Conversions between numpy and the library's Eigen types for the Python module (python/src/*.cpp).
// Every input goes through one of these: any float array-like (lists, float32, non-contiguous, Fortran order) is
// accepted; a wrong shape or a value that is not numeric raises ValueError or TypeError naming the argument and the
// shape it must have. NaN and Inf pass through to the library, which answers them with a status (as in C++), except
// where a model is built (joints, chains, pairs): there they raise ValueError.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <string>

#include <coopkin/types.hpp>

namespace coopkin_py {

namespace py = pybind11;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Pose = coopkin::Pose<double>;

/// A C-contiguous float64 view (or converted copy) of obj; TypeError naming `name` when obj is not numeric.
inline py::array_t<double, py::array::c_style | py::array::forcecast> as_array(const py::handle& obj,
                                                                               const char* name) {
  if (obj.is_none()) throw py::type_error(std::string("argument '") + name + "' must be an array, not None");
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw py::type_error(std::string("argument '") + name + "' must be a float array, not a string");
  const auto refuse = [&](const std::string& what) {
    return py::type_error(std::string("argument '") + name + "' must be a float array-like (got " + what + ")");
  };
  if (py::hasattr(obj, "mask") && py::hasattr(obj, "filled")) throw refuse("a masked array: fill it first");
  const py::array raw = py::array::ensure(obj);  // as numpy sees it, no cast yet (clears its error)
  if (!raw) throw refuse(std::string(py::str(py::type::of(obj).attr("__name__"))));
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')  // not bool, complex, strings, dates, objects or records
    throw refuse("dtype " + std::string(py::str(raw.dtype())));
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (!a) throw refuse("dtype " + std::string(py::str(raw.dtype())));
  return a;
}

inline std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    if (k) s += ", ";
    s += std::to_string(a.shape(k));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

[[noreturn]] inline void shape_error(const char* name, const std::string& want, const py::array& got) {
  throw py::value_error(std::string("argument '") + name + "' must have shape " + want + ", got " + shape_of(got));
}

/// A 1-D vector of n entries, viewed in place: no copy in C++ when obj is already a contiguous float64 array (the
/// per-tick calls pass these straight to the solvers). The view lives as long as this object.
struct VectorView {
  py::array_t<double, py::array::c_style | py::array::forcecast> array;
  Eigen::Map<const VecX> map;
};
inline VectorView view_vector(const py::handle& obj, const char* name, Eigen::Index n) {
  auto a = as_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != n) shape_error(name, "(" + std::to_string(n) + ",)", a);
  const double* p = a.data();
  return VectorView{std::move(a), Eigen::Map<const VecX>(p, n)};
}

/// A 1-D vector of n entries (n < 0: any length, at least min_size).
inline VecX to_vector(const py::handle& obj, const char* name, Eigen::Index n, Eigen::Index min_size = 0) {
  const auto a = as_array(obj, name);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n) || a.shape(0) < min_size)
    shape_error(name, n >= 0 ? "(" + std::to_string(n) + ",)" : "(n,) with n >= " + std::to_string(min_size), a);
  return Eigen::Map<const VecX>(a.data(), a.shape(0));
}

/// A fixed-size vector (3 or 6 entries).
template <int K>
Eigen::Matrix<double, K, 1> to_fixed_vector(const py::handle& obj, const char* name) {
  const auto a = as_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != K) shape_error(name, "(" + std::to_string(K) + ",)", a);
  return Eigen::Map<const Eigen::Matrix<double, K, 1>>(a.data());
}

/// A 3x3 matrix.
inline Eigen::Matrix3d to_matrix3(const py::handle& obj, const char* name) {
  const auto a = as_array(obj, name);
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) shape_error(name, "(3, 3)", a);
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(a.data());
}

/// A rows x cols matrix (cols < 0: any count).
inline MatX to_matrix(const py::handle& obj, const char* name, Eigen::Index rows, Eigen::Index cols) {
  const auto a = as_array(obj, name);
  if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || (cols >= 0 && a.shape(1) != cols))
    shape_error(name,
                "(" + (rows >= 0 ? std::to_string(rows) : std::string("N")) + ", " +
                    (cols >= 0 ? std::to_string(cols) : std::string("K")) + ")",
                a);
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(a.data(), a.shape(0),
                                                                                                  a.shape(1));
}

/// A rigid transform from a 4x4 homogeneous matrix (last row 0 0 0 1 to 1e-9) or a (rotation 3x3, translation 3)
/// pair. The rotation is passed on as given: the library checks it (invalid_input where it is not a rotation).
inline Pose to_pose(const py::handle& obj, const char* name) {
  Pose T = Pose::Identity();
  if (py::isinstance<py::tuple>(obj) && py::len(obj) == 2) {
    const py::tuple t = py::reinterpret_borrow<py::tuple>(obj);
    T.linear() = to_matrix3(t[0], name);
    T.translation() = to_fixed_vector<3>(t[1], name);
    return T;
  }
  const auto a = as_array(obj, name);
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    shape_error(name, "(4, 4) (a homogeneous transform) or a (rotation (3, 3), translation (3,)) tuple", a);
  const Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> M(a.data());
  const Eigen::RowVector4d last = M.row(3);
  if (last.allFinite() && (last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw py::value_error(std::string("argument '") + name + "': the last row of a homogeneous transform must be " +
                          "[0, 0, 0, 1]");
  T.linear() = M.topLeftCorner<3, 3>();
  T.translation() = M.topRightCorner<3, 1>();
  // NaN or Inf in the last row must not vanish with it: the pose is then not finite (a solve answers
  // non_finite_input, a model refuses it).
  if (!last.allFinite()) T.translation().setConstant(std::numeric_limits<double>::quiet_NaN());
  return T;
}

/// A pose as a new 4x4 numpy array.
inline py::array_t<double> from_pose(const Pose& T) {
  py::array_t<double> out({4, 4});
  auto m = out.mutable_unchecked<2>();
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = M(r, c);
  return out;
}

/// ValueError unless every entry is finite (model construction).
template <typename D>
void require_finite(const Eigen::MatrixBase<D>& x, const char* name) {
  if (!x.allFinite()) throw py::value_error(std::string("argument '") + name + "' must be finite (no NaN or Inf)");
}

/// Keyword arguments applied to an options object as attributes; TypeError names an unknown option, or one given a
/// value of the wrong type.
template <typename Options>
void apply_kwargs(py::object& target, const py::kwargs& kwargs, const char* type_name) {
  for (const auto& kv : kwargs) {
    const std::string key = py::str(kv.first);
    const bool field = py::hasattr(target, key.c_str()) && key.rfind("_", 0) != 0 &&
                       !py::isinstance<py::function>(target.attr(key.c_str())) &&
                       !py::hasattr(target.attr(key.c_str()), "__func__") &&
                       !PyCallable_Check(target.attr(key.c_str()).ptr());
    if (!field) throw py::type_error(std::string(type_name) + ": unknown option '" + key + "'");
    try {
      target.attr(key.c_str()) = kv.second;
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_TypeError)) throw;
      const py::object current = target.attr(key.c_str());
      throw py::type_error(std::string(type_name) + ": option '" + key + "' takes a " +
                           std::string(py::str(py::type::of(current).attr("__name__"))) + ", got " +
                           std::string(py::repr(kv.second)));
    }
  }
}

/// Options fields by name, for a readable repr.
inline std::string attrs_repr(const py::object& o, const char* name, std::initializer_list<const char*> fields) {
  std::string s = std::string(name) + "(";
  bool first = true;
  for (const char* f : fields) {
    s += (first ? "" : ", ") + std::string(f) + "=" + std::string(py::repr(o.attr(f)));
    first = false;
  }
  return s + ")";
}

/// A vector as [a, b, ...] with 6 significant digits.
inline std::string vec_str(const VecX& v) {
  std::string s = "[";
  char buf[32];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6g", i ? ", " : "", v(i));
    s += buf;
  }
  return s + "]";
}

/// The options constructor of every options class: defaults, with any field given as a keyword argument.
template <typename O, typename... Bases>
void kwargs_init(py::class_<O, Bases...>& c, const char* name) {
  c.def(py::init([name](const py::kwargs& kw) {
          py::object o = py::cast(O{});
          apply_kwargs<O>(o, kw, name);
          return o.cast<O>();
        }),
        "Defaults, with any field given as a keyword argument.");
}

/// A numpy array that refuses writes (a property's value is a copy: writing into it would be lost silently).
inline py::object read_only(py::object a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}
template <typename T>
py::object read_only_copy(const T& value) {
  return read_only(py::cast(value));
}

/// The options an entry point runs with: `options` (an Options object or None) with the keyword arguments applied
/// to a copy.
template <typename Options>
Options options_from(const py::object& options, const py::kwargs& kwargs, const char* type_name) {
  Options o{};
  if (!options.is_none()) {
    if (!py::isinstance<Options>(options))
      throw py::type_error(std::string("argument 'options' must be a coopkin.") + type_name + " or None");
    o = options.cast<Options>();
  }
  if (kwargs.size() != 0) {
    py::object target = py::cast(o);
    apply_kwargs<Options>(target, kwargs, type_name);
    o = target.cast<Options>();
  }
  return o;
}

}  // namespace coopkin_py
