# The viewer page (docs/viewer.md): three.js and esbuild from the npm registry, pinned by package-lock.json and
# installed with `npm ci` into the build tree; build.mjs bundles src/ into one self-contained HTML file,
# coopkin-viewer.html, the template that --html and coopkin-view fill with a recording.
find_program(COOPKIN_NODE NAMES node nodejs)
find_program(COOPKIN_NPM npm)
if(NOT COOPKIN_NODE OR NOT COOPKIN_NPM)
  message(FATAL_ERROR "COOPKIN_BUILD_VIEWER needs Node.js and npm (Debian 12: apt-get install nodejs npm)")
endif()
set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
file(MAKE_DIRECTORY ${npm_dir})
set(COOPKIN_VIEWER_HTML ${CMAKE_CURRENT_BINARY_DIR}/coopkin-viewer.html)
set(COOPKIN_VIEWER_HTML ${COOPKIN_VIEWER_HTML} PARENT_SCOPE)
set(COOPKIN_VIEWER_NPM_DIR ${npm_dir} PARENT_SCOPE)
set(COOPKIN_NODE ${COOPKIN_NODE} PARENT_SCOPE)
file(GLOB viewer_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/* ${CMAKE_CURRENT_SOURCE_DIR}/tests/*)
add_custom_command(
  OUTPUT ${npm_dir}/node_modules/.package-lock.json
  COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
          ${npm_dir}
  COMMAND ${COOPKIN_NPM} ci --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "viewer: npm ci (three.js, esbuild, the browser-test packages; package-lock.json)" VERBATIM)
add_custom_command(
  OUTPUT ${COOPKIN_VIEWER_HTML}
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/src ${npm_dir}/src
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/tests ${npm_dir}/tests
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${npm_dir}
  COMMAND ${COOPKIN_NODE} ${npm_dir}/build.mjs ${COOPKIN_VIEWER_HTML}
  DEPENDS ${npm_dir}/node_modules/.package-lock.json ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${viewer_src}
  COMMENT "viewer: bundle -> coopkin-viewer.html" VERBATIM)
add_custom_target(coopkin_viewer ALL DEPENDS ${COOPKIN_VIEWER_HTML})
install(FILES ${COOPKIN_VIEWER_HTML} DESTINATION ${CMAKE_INSTALL_DATADIR}/coopkin/viewer)

# coopkin-view: the pose checker for robot descriptions (needs the URDF loader).
if(TARGET coopkin::urdf)
  add_executable(coopkin-view coopkin_view.cpp)
  target_link_libraries(coopkin-view PRIVATE coopkin::urdf)
  if(TARGET coopkin_warnings)
    target_link_libraries(coopkin-view PRIVATE coopkin_warnings)
  endif()
  target_compile_definitions(coopkin-view PRIVATE COOPKIN_VIEWER_TEMPLATE="${COOPKIN_VIEWER_HTML}"
                             COOPKIN_VIEWER_INSTALLED="${CMAKE_INSTALL_DATADIR}/coopkin/viewer/coopkin-viewer.html")
  add_dependencies(coopkin-view coopkin_viewer)
  install(TARGETS coopkin-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
