// quatfeat-linearity: the linearity index of XYZ, inverse depth and the feature quaternion
// (docs/linearity.md); the whole app is src/linearity/linearity_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("linearity", argc, argv); }
