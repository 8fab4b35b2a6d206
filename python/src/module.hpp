// The parts of the Python module, each bound by its own file.
#pragma once

#include <nanobind/nanobind.h>

namespace quatfeat::python {

/// quatfeat.batch: boxplus, boxminus, transform and project over rows of arrays (batch.cpp).
void bindBatch(nanobind::module_& m);

/// bundle_adjust, triangulation_experiment and init_bound over the apps' modules (apps.cpp).
void bindApps(nanobind::module_& m);

}  // namespace quatfeat::python
