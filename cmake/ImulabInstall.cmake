# The installable C++ library (issue 8): `cmake --install build --prefix P`
# puts the headers under P/include/imulab (the src/ layout kept, so the
# project's own `#include "fusion/vqf.hpp"` spelling works with one include
# directory), the static libraries under P/lib, a CMake package
# (find_package(imulab) -> imulab::imulab) under P/lib/cmake/imulab and a
# pkg-config file P/lib/pkgconfig/imulab.pc. Everything here is in the
# install component `imulab_dev`, so `cmake --install build --component
# imulab_dev` installs the library alone (what the consumer test does).
# Included by the top CMakeLists.txt after every library target exists.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(IMULAB_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/imulab)
set(IMULAB_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/imulab)

# The component libraries: every static library imulab_* defined under src/
# and web/ (found by walking the directories, so a new layer is installed
# without an edit here). Not here: the LD_PRELOAD library (a shared
# plug-in, installed to lib/imulab by src/preload) and the launcher (it
# embeds the build tree's path of that plug-in).
function(_imulab_collect_libraries dir out)
  set(found "")
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "STATIC_LIBRARY" AND t MATCHES "^imulab_" AND NOT t STREQUAL "imulab_launcher")
      list(APPEND found ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    _imulab_collect_libraries(${sub} sub_found)
    list(APPEND found ${sub_found})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
set(IMULAB_COMPONENT_LIBRARIES "")
get_property(_imulab_top_subdirs DIRECTORY ${PROJECT_SOURCE_DIR} PROPERTY SUBDIRECTORIES)
foreach(dir IN LISTS _imulab_top_subdirs)
  if(dir MATCHES "^${PROJECT_SOURCE_DIR}/(src|web)(/|$)")
    _imulab_collect_libraries(${dir} _found)
    list(APPEND IMULAB_COMPONENT_LIBRARIES ${_found})
  endif()
endforeach()

# The libraries publish ${PROJECT_SOURCE_DIR}/src as their include
# directory; an exported target may not name the source tree, so that path
# becomes build-only and the installed include directory takes its place.
foreach(t IN LISTS IMULAB_COMPONENT_LIBRARIES)
  get_target_property(_dirs ${t} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs)
    set(_fixed "")
    foreach(d IN LISTS _dirs)
      if(d STREQUAL "${PROJECT_SOURCE_DIR}/src")
        list(APPEND _fixed "$<BUILD_INTERFACE:${d}>" "$<INSTALL_INTERFACE:${IMULAB_INSTALL_INCLUDEDIR}>")
      else()
        list(APPEND _fixed "${d}")
      endif()
    endforeach()
    set_property(TARGET ${t} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endif()
endforeach()

# The umbrella: imulab::imulab links every component (an executable named
# imulab exists, hence the target's own name).
add_library(imulab_umbrella INTERFACE)
target_link_libraries(imulab_umbrella INTERFACE ${IMULAB_COMPONENT_LIBRARIES})
set_target_properties(imulab_umbrella PROPERTIES EXPORT_NAME imulab)
add_library(imulab::imulab ALIAS imulab_umbrella)

install(TARGETS ${IMULAB_COMPONENT_LIBRARIES} imulab_umbrella EXPORT imulabTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT imulab_dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT imulab_dev
  INCLUDES DESTINATION ${IMULAB_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/ DESTINATION ${IMULAB_INSTALL_INCLUDEDIR} COMPONENT imulab_dev
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
install(EXPORT imulabTargets NAMESPACE imulab:: DESTINATION ${IMULAB_INSTALL_CMAKEDIR} COMPONENT imulab_dev)

# The pkg-config modules the components link as PkgConfig::NAME (static
# libraries carry their private links to the consumer): the package config
# recreates those imported targets, and imulab.pc requires the modules.
set(_imulab_pkgconfig_module_TOMLPP tomlplusplus)
set(_imulab_pkgconfig_module_MOSQUITTO libmosquitto)
set(IMULAB_CONFIG_PKGCONFIG "")
set(IMULAB_PC_REQUIRES "eigen3 fmt nlohmann_json hdf5 zlib")
set(_seen "")
foreach(t IN LISTS IMULAB_COMPONENT_LIBRARIES)
  get_target_property(_links ${t} LINK_LIBRARIES)
  foreach(l IN LISTS _links)
    if(l MATCHES "^PkgConfig::(.+)$" AND NOT CMAKE_MATCH_1 IN_LIST _seen)
      set(_name ${CMAKE_MATCH_1})
      list(APPEND _seen ${_name})
      if(NOT DEFINED _imulab_pkgconfig_module_${_name})
        message(FATAL_ERROR "cmake/ImulabInstall.cmake: ${t} links PkgConfig::${_name}: add its module name here")
      endif()
      set(_module ${_imulab_pkgconfig_module_${_name}})
      string(APPEND IMULAB_CONFIG_PKGCONFIG
        "if(NOT TARGET PkgConfig::${_name})\n  pkg_check_modules(${_name} REQUIRED IMPORTED_TARGET GLOBAL ${_module})\nendif()\n")
      string(APPEND IMULAB_PC_REQUIRES " ${_module}")
    endif()
  endforeach()
endforeach()

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/imulabConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/imulabConfig.cmake INSTALL_DESTINATION ${IMULAB_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/imulabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)  # 0.x: a minor release may break the API
install(FILES ${PROJECT_BINARY_DIR}/cmake/imulabConfig.cmake ${PROJECT_BINARY_DIR}/cmake/imulabConfigVersion.cmake
  DESTINATION ${IMULAB_INSTALL_CMAKEDIR} COMPONENT imulab_dev)

# pkg-config: static archives that refer to one another, so the link line
# groups them (GNU ld resolves the cycle-free chain in any order then).
set(IMULAB_PC_LIBS "")
foreach(t IN LISTS IMULAB_COMPONENT_LIBRARIES)
  string(APPEND IMULAB_PC_LIBS " -l${t}")
endforeach()
# Relocatable: the prefix relative to the .pc file's own directory.
file(RELATIVE_PATH IMULAB_PC_PREFIX_FROM_PCFILEDIR /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(${PROJECT_SOURCE_DIR}/cmake/imulab.pc.in ${PROJECT_BINARY_DIR}/cmake/imulab.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/cmake/imulab.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT imulab_dev)
