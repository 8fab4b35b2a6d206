// quatfeat-linearity: the linearity index of XYZ, inverse depth and the feature quaternion
// (docs/linearity.md); the whole app is src/linearity/linearity_app.
#include "common/cli.hpp"
#include "linearity/linearity_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::linearity;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
