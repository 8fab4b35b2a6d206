// quatfeat-triangulation: the paper's Test 1 (section IV-A) and the depth/noise sweep; the
// whole app is src/triangulation/triangulation_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("triangulation", argc, argv); }
