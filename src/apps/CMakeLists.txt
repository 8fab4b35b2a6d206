# quatfeat_app_registry: the list of the apps (registry.cpp), which the executables' mains,
# the Python module and the CLI fuzzer read. It links every app module the build has: the
# bundle-adjustment apps only with Ceres (src/bundle_adjustment makes its library then).
add_library(quatfeat_app_registry STATIC registry.cpp)
quatfeat_module_includes(quatfeat_app_registry)
target_link_libraries(quatfeat_app_registry
  PUBLIC quatfeat_common nlohmann_json::nlohmann_json
  PRIVATE quatfeat_triangulation quatfeat_vio quatfeat_linearity quatfeat_numeric_edges)
if(TARGET quatfeat_bundle_adjustment)
  target_link_libraries(quatfeat_app_registry PRIVATE quatfeat_bundle_adjustment)
  target_compile_definitions(quatfeat_app_registry PRIVATE QUATFEAT_APPS_HAVE_BUNDLE_ADJUSTMENT=1)
endif()
quatfeat_add_dev_target(quatfeat_app_registry)
