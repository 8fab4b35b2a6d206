// quatfeat-observability: the local observability of the VIO filters along a simulated
// flight; the whole app is src/vio/observability_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("observability", argc, argv); }
