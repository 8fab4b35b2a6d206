# Installs quatfeat's Development component into the build tree and builds and runs a small
# consumer project against the installed package with find_package(quatfeat 0.1 CONFIG).
if(NOT QUATFEAT_INSTALL)
  return()
endif()
add_test(NAME Consumer.InstalledPackage
  COMMAND ${CMAKE_COMMAND}
    -DQUATFEAT_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DEXPECT_CERES=${QUATFEAT_HAVE_CERES}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(Consumer.InstalledPackage PROPERTIES TIMEOUT 600)
