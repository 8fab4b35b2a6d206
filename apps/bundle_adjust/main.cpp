// quatfeat-bundle-adjust: bundle adjustment of a BAL problem (or a synthetic one); the whole
// app is src/bundle_adjustment/bundle_adjust_app.
#include "bundle_adjustment/bundle_adjust_app.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::bundle_adjust;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
