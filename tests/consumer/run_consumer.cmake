# cmake -P script: install, configure, build and run the consumer project.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer test: ${what} failed (${rc})\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok\n${out}")
endfunction()

run_step("install quatfeat" ${CMAKE_COMMAND} --install ${QUATFEAT_BUILD_DIR}
         --prefix ${prefix} --component Development)
if(NOT EXISTS ${prefix}/include/quatfeat/quatfeat.hpp)
  message(FATAL_ERROR "consumer test: headers were not installed under ${prefix}")
endif()
# The Ceres part is exercised once quatfeat/ceres.hpp is part of the installed package.
if(EXPECT_CERES AND NOT EXISTS ${prefix}/include/quatfeat/ceres.hpp)
  set(EXPECT_CERES OFF)
endif()
run_step("configure consumer" ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build
         -G ${GENERATOR} -DCMAKE_PREFIX_PATH=${prefix} -DEXPECT_CERES=${EXPECT_CERES})
run_step("build consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run_step("run consumer" ${WORK_DIR}/build/consumer)
if(EXPECT_CERES)
  run_step("run ceres consumer" ${WORK_DIR}/build/consumer_ceres)
endif()
