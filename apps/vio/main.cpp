// quatfeat-vio: the paper's Test 3 (section IV-C), simulated quadcopter VIO with three
// EKF feature parameterizations; the whole app is src/vio/vio_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("vio", argc, argv); }
