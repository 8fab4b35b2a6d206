# Support code for the apps: one small static library per topic, each with its own tests.
# Headers are included as "<topic>/<file>.hpp".

# quatfeat_module_includes(<target>): <target>, and what links it, find the headers of the
# folder of src/ that defines it as "<folder>/<file>.hpp", and no other folder's. Its include
# root is a folder of the build tree holding only a link to src/<folder>, so a module that
# includes another module's header must link that module's library. (The root's path ends in
# src/ so that clang-tidy's header filter takes these headers as src/'s.)
function(quatfeat_module_includes target)
  get_filename_component(folder "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  set(root "${PROJECT_BINARY_DIR}/module_roots/${folder}/src")
  if(NOT EXISTS "${root}/${folder}")
    file(MAKE_DIRECTORY "${root}")
    file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}" "${root}/${folder}" SYMBOLIC)
  endif()
  target_include_directories(${target} PUBLIC "${root}")
endfunction()

find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(common)
add_subdirectory(triangulation)
add_subdirectory(bundle_adjustment)  # needs Ceres: returns early without it
add_subdirectory(vio)
add_subdirectory(numeric_edges)
add_subdirectory(linearity)
add_subdirectory(apps)           # the registry of the apps: after their modules

# Every library above, exported to the build tree (quatfeat-prebuilt.cmake) so that a build of
# the Python module alone can link this build's objects instead of compiling src/ again
# (QUATFEAT_PREBUILT_LIBRARIES in the top-level CMakeLists.txt; scripts/test.sh builds with
# -DCMAKE_POSITION_INDEPENDENT_CODE=ON and passes its folder to the wheel's build). The core
# targets they link are resolved through the build-tree export of cmake/QuatfeatInstall.cmake.
if(QUATFEAT_INSTALL)
  set(QUATFEAT_PREBUILT_ARCHIVES "")
  get_property(_quatfeat_dirs DIRECTORY PROPERTY SUBDIRECTORIES)
  foreach(_quatfeat_dir IN LISTS _quatfeat_dirs)
    get_property(_quatfeat_targets DIRECTORY ${_quatfeat_dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(_quatfeat_target IN LISTS _quatfeat_targets)
      get_target_property(_quatfeat_type ${_quatfeat_target} TYPE)
      if(_quatfeat_type STREQUAL "STATIC_LIBRARY")
        list(APPEND QUATFEAT_PREBUILT_ARCHIVES ${_quatfeat_target})
      endif()
    endforeach()
  endforeach()
  export(TARGETS ${QUATFEAT_PREBUILT_ARCHIVES} quatfeat_dev_flags NAMESPACE quatfeat_prebuilt::
         FILE ${PROJECT_BINARY_DIR}/quatfeat-prebuilt-targets.cmake)
  string(TOUPPER "${CMAKE_BUILD_TYPE}" _quatfeat_build_type_upper)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/quatfeat-prebuilt.cmake.in
                 ${PROJECT_BINARY_DIR}/quatfeat-prebuilt.cmake @ONLY)
endif()
