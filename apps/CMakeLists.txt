# The apps: thin mains over src/. Each app lives in its own folder.
foreach(app triangulation init_bound bundle_adjust ba_benchmark vio benchmarks demo)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${app}/CMakeLists.txt)
    add_subdirectory(${app})
  endif()
endforeach()
if(QUATFEAT_INSTALL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plots)
  install(DIRECTORY plots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/quatfeat/plots
          FILES_MATCHING PATTERN "*.py")
endif()
