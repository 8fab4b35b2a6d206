// quatfeat-bundle-adjust: bundle adjustment of a BAL problem (or a synthetic one); the whole
// app is src/bundle_adjustment/bundle_adjust_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("bundle_adjust", argc, argv); }
