# The Python module (COOPKIN_BUILD_PYTHON=ON): the package `coopkin` = python/coopkin/*.py + the pybind11 extension
# coopkin._coopkin, built for Debian's interpreter /usr/bin/python3 (where Debian's numpy, pybind11 and PyKDL live)
# unless Python_EXECUTABLE says otherwise. In the build tree the package is ${CMAKE_BINARY_DIR}/python/coopkin
# (PYTHONPATH=<build>/python); installed, <prefix>/${COOPKIN_PYTHON_INSTALL_DIR}/coopkin.
if(NOT COOPKIN_HAVE_URDF)
  message(FATAL_ERROR "COOPKIN_BUILD_PYTHON needs urdfdom (liburdfdom-dev): the module includes the URDF loader")
endif()
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.7 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "COOPKIN_BUILD_PYTHON needs pybind11 (Debian: pybind11-dev python3-pybind11)")
endif()
message(STATUS "coopkin: Python module for ${Python_EXECUTABLE} (Python ${Python_VERSION})")
set(COOPKIN_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the package coopkin, relative to the prefix (Debian's layout)")

# One translation unit per part, so that they build in parallel; the solves come precompiled from coopkin::instances.
pybind11_add_module(coopkin_python MODULE NO_EXTRAS
  src/module.cpp src/bind_model.cpp src/bind_solve.cpp src/bind_tools.cpp)
set_target_properties(coopkin_python PROPERTIES OUTPUT_NAME _coopkin
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/coopkin)
target_link_libraries(coopkin_python PRIVATE coopkin_instances coopkin_urdf)
# A test build's COOPKIN_TEST_OPTIMIZATION (tests/CMakeLists.txt; scripts/test's gcc build: -O1) applies to the
# bindings too: they are glue (conversions, pybind11's tables), the solves they call are the instances' (31 % less
# compile for bind_tools.cpp, side by side).
if(COOPKIN_BUILD_TESTS AND COOPKIN_TEST_OPTIMIZATION)
  target_compile_options(coopkin_python PRIVATE ${COOPKIN_TEST_OPTIMIZATION})
endif()
if(COOPKIN_TOP_LEVEL)
  target_link_libraries(coopkin_python PRIVATE coopkin_warnings)
  # GCC 12 reports a use-after-free inside Eigen's aligned_free on a vector assignment that cannot reallocate.
  target_compile_options(coopkin_python PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-use-after-free>)
endif()
set(_coopkin_py_files __init__.py replay.py)
foreach(f ${_coopkin_py_files})
  configure_file(coopkin/${f} ${CMAKE_BINARY_DIR}/python/coopkin/${f} COPYONLY)
endforeach()
install(TARGETS coopkin_python LIBRARY DESTINATION ${COOPKIN_PYTHON_INSTALL_DIR}/coopkin)
foreach(f ${_coopkin_py_files})
  install(FILES coopkin/${f} DESTINATION ${COOPKIN_PYTHON_INSTALL_DIR}/coopkin)
endforeach()
set(COOPKIN_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
