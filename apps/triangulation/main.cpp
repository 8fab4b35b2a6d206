// quatfeat-triangulation: the paper's Test 1 (section IV-A) and the depth/noise sweep; the
// whole app is src/triangulation/triangulation_app.
#include "common/cli.hpp"
#include "triangulation/triangulation_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::triangulation;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
