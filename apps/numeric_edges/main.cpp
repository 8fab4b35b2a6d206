// quatfeat-numeric-edges: how accurate the feature quaternion's operations are, in float and
// double, at their numeric edges; the whole app is src/numeric_edges/numeric_edges_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("numeric_edges", argc, argv); }
