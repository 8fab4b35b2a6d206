# quatfeat-benchmarks: Google Benchmark micro-benchmarks (manifolds, costs, core math).
if(NOT QUATFEAT_BUILD_BENCHMARKS OR NOT QUATFEAT_HAVE_CERES)
  return()
endif()
find_package(benchmark REQUIRED)
add_executable(quatfeat-benchmarks benchmarks.cpp)
target_link_libraries(quatfeat-benchmarks PRIVATE quatfeat::ceres benchmark::benchmark)
quatfeat_add_dev_target(quatfeat-benchmarks)
