// quatfeat-init-bound: the paper's Test 2 (section IV-B); the whole app is
// src/triangulation/init_bound_app.
#include "common/cli.hpp"
#include "triangulation/init_bound_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::init_bound;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
