# The Python module imulab (README.md here): imulab/_imulab*.so (pybind11
# over the C++ libraries) and imulab/__init__.py, laid out in
# ${build}/python/imulab so PYTHONPATH=${build}/python imports it from the
# build tree; `cmake --install` puts the package in
# ${prefix}/lib/python3/dist-packages (on Debian's sys.path for /usr/local).
pybind11_add_module(imulab_python MODULE src/module.cpp)
target_link_libraries(imulab_python PRIVATE imulab_core imulab_fusion imulab_calib imulab_record imulab_sim imulab_stats)
set(IMULAB_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/imulab)
set_target_properties(imulab_python PROPERTIES OUTPUT_NAME _imulab LIBRARY_OUTPUT_DIRECTORY ${IMULAB_PYTHON_PACKAGE_DIR})
# The pure-Python part, copied beside the extension at each build.
add_custom_command(TARGET imulab_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/imulab/__init__.py
          ${IMULAB_PYTHON_PACKAGE_DIR}/__init__.py)

set(IMULAB_PYTHON_INSTALL_DIR lib/python3/dist-packages/imulab CACHE STRING
    "Where cmake --install puts the Python package, relative to the prefix")
install(TARGETS imulab_python LIBRARY DESTINATION ${IMULAB_PYTHON_INSTALL_DIR} COMPONENT imulab_python)
install(FILES imulab/__init__.py DESTINATION ${IMULAB_PYTHON_INSTALL_DIR} COMPONENT imulab_python)

if(IMULAB_BUILD_TESTS)
  set(python_env "IMULAB_BIN=$<TARGET_FILE:imulab>")
  set(python_label "")
  if(IMULAB_SANITIZE_LABEL)
    # A sanitized build's module in Debian's uninstrumented python3: the
    # runtime must be loaded before libc, and libstdc++ with it, or its
    # __cxa_throw interceptor finds no real one (python3 is C) and the first
    # exception aborts; CPython's deliberate leaks at exit are not ours.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    get_filename_component(libstdcxx "${libstdcxx}" REALPATH)
    list(APPEND python_env "LD_PRELOAD=${IMULAB_SANITIZER_RUNTIME}:${libstdcxx}" "ASAN_OPTIONS=detect_leaks=0")
    set(python_label ${IMULAB_SANITIZE_LABEL})
  endif()
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES LABELS "unit;${python_label}" TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;${python_env}")
  # The same suite against what `cmake --install` puts in a prefix.
  add_test(NAME python.pytest_installed
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_installed.sh ${PROJECT_BINARY_DIR} ${Python_EXECUTABLE}
            ${CMAKE_CURRENT_SOURCE_DIR}/tests ${CMAKE_CURRENT_BINARY_DIR}/installed_test)
  set_tests_properties(python.pytest_installed PROPERTIES LABELS "e2e;${python_label}" TIMEOUT 300
    ENVIRONMENT "${python_env}")
endif()
