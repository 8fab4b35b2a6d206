// quatfeat-vio: the paper's Test 3 (section IV-C), simulated quadcopter VIO with three
// EKF feature parameterizations; the whole app is src/vio/vio_app.
#include "common/cli.hpp"
#include "vio/vio_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::vio;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
