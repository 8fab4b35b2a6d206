// quatfeat-ba-benchmark: convergence of bundle adjustment with every point
// parameterization; the whole app is src/bundle_adjustment/ba_benchmark_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("ba_benchmark", argc, argv); }
