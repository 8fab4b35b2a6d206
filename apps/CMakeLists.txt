# The apps: thin mains over src/. Each app lives in its own folder.

# quatfeat_add_app(<name>): the executable <name> from main.cpp, which runs its app through
# the registry (src/apps/registry.hpp), with our warnings and its install rule. <name> is
# recorded in the global property QUATFEAT_APP_EXECUTABLES (the registry's test compares).
function(quatfeat_add_app name)
  add_executable(${name} main.cpp)
  target_link_libraries(${name} PRIVATE quatfeat_app_registry)
  set_property(GLOBAL APPEND PROPERTY QUATFEAT_APP_EXECUTABLES ${name})
  quatfeat_add_dev_target(${name})
  if(QUATFEAT_INSTALL)
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()

if(QUATFEAT_BUILD_APPS)
  add_subdirectory(triangulation)
  add_subdirectory(init_bound)
  add_subdirectory(bundle_adjust)  # needs Ceres
  add_subdirectory(ba_benchmark)   # needs Ceres
  add_subdirectory(ba_generate)    # needs Ceres
  add_subdirectory(vio)
  add_subdirectory(numeric_edges)
  add_subdirectory(linearity)
  add_subdirectory(observability)
  if(QUATFEAT_INSTALL)
    install(DIRECTORY plots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/quatfeat/plots
            FILES_MATCHING PATTERN "*.py")
  endif()
endif()
# The Google Benchmark micro-benchmarks (QUATFEAT_BUILD_BENCHMARKS, need Ceres).
add_subdirectory(benchmarks)
