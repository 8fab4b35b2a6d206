// quatfeat: the Eigen-only core. Ceres plug-ins: #include <quatfeat/ceres.hpp>.
#pragma once

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/camera.hpp"
#include "quatfeat/cheirality.hpp"
#include "quatfeat/constants.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/initialization.hpp"
#include "quatfeat/jpl.hpp"
#include "quatfeat/measurement.hpp"
#include "quatfeat/parameterizations.hpp"
#include "quatfeat/projection.hpp"
#include "quatfeat/so3.hpp"
#include "quatfeat/transform.hpp"
#include "quatfeat/version.hpp"
