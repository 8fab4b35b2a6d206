// quatfeat-ba-generate: hard synthetic bundle-adjustment problems as BAL files; the whole
// app is src/bundle_adjustment/ba_generate_app.
#include "bundle_adjustment/ba_generate_app.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::ba_generate;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
