// quatfeat-observability: the local observability of the VIO filters along a simulated
// flight; the whole app is src/vio/observability_app.
#include "common/cli.hpp"
#include "vio/observability_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::observability;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
