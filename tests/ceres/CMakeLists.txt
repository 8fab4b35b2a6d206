# Tests of the Ceres plug-ins (quatfeat::ceres); suites are named Ceres*.
if(NOT QUATFEAT_HAVE_CERES)
  return()
endif()

quatfeat_add_test(quatfeat_ceres_manifold_test
  SOURCES feature_quaternion_manifold_test.cpp
  LIBS quatfeat::ceres GTest::gmock)

quatfeat_add_test(quatfeat_ceres_cost_test
  SOURCES reprojection_cost_test.cpp bal_inverse_depth_test.cpp bal_side_test.cpp
  LIBS quatfeat::ceres)

quatfeat_add_test(quatfeat_ceres_cheiral_test
  SOURCES cheiral_manifold_test.cpp
  LIBS quatfeat::ceres GTest::gmock)

# Its own executable: ceres/manifold_test_utils.h may be included in one file per program.
quatfeat_add_test(quatfeat_ceres_cheiral_inverse_depth_test
  SOURCES cheiral_inverse_depth_test.cpp
  LIBS quatfeat::ceres GTest::gmock)

quatfeat_add_test(quatfeat_ceres_active_set_test
  SOURCES cheirality_active_set_test.cpp
  LIBS quatfeat::ceres)
