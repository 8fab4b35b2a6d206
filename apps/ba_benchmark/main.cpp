// quatfeat-ba-benchmark: convergence of bundle adjustment with every point
// parameterization; the whole app is src/bundle_adjustment/ba_benchmark_app.
#include "bundle_adjustment/ba_benchmark_app.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::ba_benchmark;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
