// quatfeat-init-bound: the paper's Test 2 (section IV-B); the whole app is
// src/triangulation/init_bound_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("init_bound", argc, argv); }
