# quatfeat_triangulation: the paper's Tests 1 (two-view triangulation) and 2 (initialization
# bound) as a library; apps/triangulation and apps/init_bound are thin mains over it.
add_library(quatfeat_triangulation STATIC
  experiment.cpp
  init_bound.cpp
  init_bound_app.cpp
  report.cpp
  sweep.cpp
  triangulation_app.cpp)
quatfeat_module_includes(quatfeat_triangulation)
target_link_libraries(quatfeat_triangulation PUBLIC quatfeat::quatfeat quatfeat_common
  nlohmann_json::nlohmann_json Threads::Threads)
# The SphereManifold<4> baseline exists only with Ceres (sphere_point.hpp).
if(QUATFEAT_HAVE_CERES)
  target_link_libraries(quatfeat_triangulation PUBLIC Ceres::ceres)
  target_compile_definitions(quatfeat_triangulation PUBLIC QUATFEAT_TRIANGULATION_HAVE_SPHERE=1)
endif()
quatfeat_add_dev_target(quatfeat_triangulation)
quatfeat_fuzz_coverage(SOURCES triangulation_app.cpp init_bound_app.cpp)
