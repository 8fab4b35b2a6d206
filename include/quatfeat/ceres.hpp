// quatfeat: the Ceres plug-ins (target quatfeat::ceres). The Eigen-only core is
// quatfeat/quatfeat.hpp.
#pragma once

#include "quatfeat/ceres/bal_inverse_depth.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"
#include "quatfeat/ceres/feature_quaternion_manifold.hpp"
#include "quatfeat/ceres/feature_reprojection.hpp"
