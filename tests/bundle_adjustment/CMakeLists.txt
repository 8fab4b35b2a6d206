# Tests of src/bundle_adjustment and the quatfeat-bundle-adjust app; suites are named
# BundleAdjustment*.
if(NOT TARGET quatfeat_bundle_adjustment)
  return()
endif()
find_package(BZip2 REQUIRED)

quatfeat_add_test(quatfeat_bundle_adjustment_test
  SOURCES bal_problem_test.cpp bundle_adjuster_test.cpp
  LIBS quatfeat_bundle_adjustment BZip2::BZip2)

# The app's exit codes: bad files and flags give 2 and a message, the synthetic run 0.
if(TARGET quatfeat-bundle-adjust)
  set(expect sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
  set(app $<TARGET_FILE:quatfeat-bundle-adjust>)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
  foreach(case truncated bad_index non_finite)
    add_test(NAME BundleAdjustmentApp.MalformedFile_${case}
             COMMAND ${expect} 2 "${case}.txt:[0-9]+: " ${app} --quiet --bal ${data}/${case}.txt)
  endforeach()
  add_test(NAME BundleAdjustmentApp.MissingFile
           COMMAND ${expect} 2 "/nonexistent/x.txt: cannot open" ${app} --quiet --bal /nonexistent/x.txt)
  add_test(NAME BundleAdjustmentApp.OutOfRangeFlag
           COMMAND ${expect} 2 "threads" ${app} --threads 0)
  add_test(NAME BundleAdjustmentApp.SyntheticSolves
           COMMAND ${expect} 0 "termination +CONVERGENCE" ${app} --quiet --points quaternion
                   --synthetic-points 60 --max-iterations 30
                   --json ${CMAKE_CURRENT_BINARY_DIR}/synthetic.json)
endif()
