# quatfeat_colmap: COLMAP sparse models read and written (text and binary); Eigen only, so
# it is built with or without Ceres.
add_library(quatfeat_colmap STATIC colmap_model.cpp)
quatfeat_module_includes(quatfeat_colmap)
target_link_libraries(quatfeat_colmap PUBLIC quatfeat::quatfeat PRIVATE quatfeat_common)
quatfeat_add_dev_target(quatfeat_colmap)
quatfeat_fuzz_coverage(TARGETS quatfeat_colmap)

# quatfeat_bundle_adjustment: BAL problems (reader, writer, synthetic and stress problems,
# depth perturbation) and their Ceres bundle adjustment; the apps are thin mains over it.
if(NOT QUATFEAT_HAVE_CERES)
  message(STATUS "quatfeat: bundle adjustment needs Ceres: skipped")
  return()
endif()
# .bz2 BAL files are read with libbz2 (Debian: libbz2-dev).
find_package(BZip2 REQUIRED)

# quatfeat_bal: the BAL reader and writer alone (what the fuzzers link).
add_library(quatfeat_bal STATIC bal_problem.cpp)
quatfeat_module_includes(quatfeat_bal)
target_link_libraries(quatfeat_bal PUBLIC quatfeat::ceres PRIVATE quatfeat_common BZip2::BZip2)
quatfeat_add_dev_target(quatfeat_bal)
quatfeat_fuzz_coverage(TARGETS quatfeat_bal)

add_library(quatfeat_bundle_adjustment STATIC
  benchmark.cpp bundle_adjuster.cpp camera_accuracy.cpp iteration_cost.cpp report_table.cpp
  triangulate.cpp   stress_problem.cpp
  bundle_adjust_app.cpp ba_benchmark_app.cpp ba_generate_app.cpp colmap_bal.cpp)
quatfeat_module_includes(quatfeat_bundle_adjustment)
target_link_libraries(quatfeat_bundle_adjustment
  PUBLIC quatfeat_bal quatfeat_colmap quatfeat::ceres quatfeat_common nlohmann_json::nlohmann_json)
quatfeat_add_dev_target(quatfeat_bundle_adjustment)
quatfeat_fuzz_coverage(SOURCES bundle_adjust_app.cpp ba_benchmark_app.cpp ba_generate_app.cpp)
