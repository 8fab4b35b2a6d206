# The apps: thin mains over src/. Each app lives in its own folder.
if(QUATFEAT_BUILD_APPS)
  add_subdirectory(triangulation)
  add_subdirectory(init_bound)
  add_subdirectory(bundle_adjust)  # needs Ceres
  add_subdirectory(ba_benchmark)   # needs Ceres
  add_subdirectory(vio)
  add_subdirectory(numeric_edges)
  if(QUATFEAT_INSTALL)
    install(DIRECTORY plots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/quatfeat/plots
            FILES_MATCHING PATTERN "*.py")
  endif()
endif()
# The Google Benchmark micro-benchmarks (QUATFEAT_BUILD_BENCHMARKS, need Ceres).
add_subdirectory(benchmarks)
