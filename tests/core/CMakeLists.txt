# Core tests: the math of include/quatfeat/*.hpp, typed over float and double.
# Test suites are named Core* so that `ctest -R Core` selects them.
foreach(name jpl feature_quaternion transform measurement parameterizations initialization
        readme_example)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.cpp)
    quatfeat_add_test(core_${name}_test SOURCES ${name}_test.cpp)
  endif()
endforeach()

# ceres::Jet through the core (autodiff against the analytic Jacobians). Ceres is linked
# into this executable only: the core itself is Eigen-only.
if(QUATFEAT_HAVE_CERES AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/jet_test.cpp)
  quatfeat_add_test(core_jet_test SOURCES jet_test.cpp LIBS Ceres::ceres)
endif()
