# Core tests: the math of include/quatfeat/*.hpp, typed over float and double.
# Test suites are named Core* so that `ctest -R Core` selects them.
foreach(name jpl so3 feature_quaternion transform measurement parameterizations initialization
        cheirality readme_example)
  quatfeat_add_test(core_${name}_test SOURCES ${name}_test.cpp)
endforeach()

# ceres::Jet through the core (autodiff against the analytic Jacobians). Ceres is linked
# into this executable only: the core itself is Eigen-only.
if(QUATFEAT_HAVE_CERES)
  quatfeat_add_test(core_jet_test SOURCES jet_test.cpp LIBS Ceres::ceres)
endif()
