# Builds and runs a small consumer project (project/) with find_package(quatfeat 0.1 CONFIG):
# Consumer.InstalledPackage against quatfeat's Development component installed into the
# build tree, Consumer.BuildTree against the build tree itself (quatfeat_DIR).
if(NOT QUATFEAT_INSTALL)
  return()
endif()
foreach(mode install build-tree)
  if(mode STREQUAL "install")
    set(name Consumer.InstalledPackage)
  else()
    set(name Consumer.BuildTree)
  endif()
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND}
      -DMODE=${mode}
      -DQUATFEAT_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work-${mode}
      -DGENERATOR=${CMAKE_GENERATOR}
      -DEXPECT_CERES=${QUATFEAT_HAVE_CERES}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endforeach()
