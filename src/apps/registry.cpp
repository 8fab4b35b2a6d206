#include "apps/registry.hpp"

#include <iostream>

#include "common/cli.hpp"
#include "linearity/linearity_app.hpp"
#include "numeric_edges/numeric_edges_app.hpp"
#include "triangulation/init_bound_app.hpp"
#include "triangulation/triangulation_app.hpp"
#include "vio/observability_app.hpp"
#include "vio/vio_app.hpp"
#ifdef QUATFEAT_APPS_HAVE_BUNDLE_ADJUSTMENT
#include "bundle_adjustment/ba_benchmark_app.hpp"
#include "bundle_adjustment/ba_generate_app.hpp"
#include "bundle_adjustment/bundle_adjust_app.hpp"
#endif

namespace quatfeat::apps {

namespace {

// The entry of the module in namespace quatfeat::apps::<module>.
#define QUATFEAT_APP(module, summary) \
  makeApp<module::Options, &module::parse, &module::run>(#module, module::kName, summary)

std::vector<AppEntry> makeApps() {
  return {
      QUATFEAT_APP(triangulation,
                   "Test 1 (paper IV-A, Fig. 4): two-view triangulation and "
                   "the depth/noise sweep"),
      QUATFEAT_APP(init_bound,
                   "Test 2 (paper IV-B, Fig. 5): a feature initialized at "
                   "infinity along its first bearing"),
#ifdef QUATFEAT_APPS_HAVE_BUNDLE_ADJUSTMENT
      QUATFEAT_APP(bundle_adjust,
                   "bundle adjustment of a BAL problem, a COLMAP model or a "
                   "synthetic problem with Ceres"),
      QUATFEAT_APP(ba_benchmark,
                   "how often each point parameterization converges on real "
                   "bundle adjustment problems"),
      QUATFEAT_APP(ba_generate,
                   "hard synthetic bundle adjustment problems written as BAL "
                   "files"),
#endif
      QUATFEAT_APP(vio,
                   "Test 3 (paper IV-C, Fig. 6): simulated quadcopter VIO with the EKF "
                   "feature parameterizations"),
      QUATFEAT_APP(linearity,
                   "Civera et al.'s linearity index of the point "
                   "parameterizations"),
      QUATFEAT_APP(observability,
                   "what the VIO filters can observe along a simulated "
                   "flight"),
      QUATFEAT_APP(numeric_edges,
                   "the feature quaternion's accuracy in float and double at "
                   "its numeric edges"),
  };
}

#undef QUATFEAT_APP

}  // namespace

const std::vector<AppEntry>& apps() {
  static const std::vector<AppEntry> entries = makeApps();
  return entries;
}

const AppEntry* findApp(std::string_view name) {
  for (const AppEntry& entry : apps()) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

int runMain(std::string_view name, int argc, char** argv) {
  const AppEntry* entry = findApp(name);
  if (entry == nullptr) {
    std::cerr << "quatfeat: no app named " << name << " in this build\n";
    return kExitFailure;
  }
  return entry->call(arguments(argc, argv), std::cout, std::cerr, nullptr, nullptr);
}

}  // namespace quatfeat::apps
