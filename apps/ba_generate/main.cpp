// quatfeat-ba-generate: hard synthetic bundle-adjustment problems as BAL files; the whole
// app is src/bundle_adjustment/ba_generate_app.
// It runs through the registry of the apps (src/apps/registry.hpp).
#include "apps/registry.hpp"

int main(int argc, char** argv) { return quatfeat::apps::runMain("ba_generate", argc, argv); }
