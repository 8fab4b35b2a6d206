// quatfeat-numeric-edges: how accurate the feature quaternion's operations are, in float and
// double, at their numeric edges; the whole app is src/numeric_edges/numeric_edges_app.
#include "common/cli.hpp"
#include "numeric_edges/numeric_edges_app.hpp"

int main(int argc, char** argv) {
  namespace app = quatfeat::apps::numeric_edges;
  app::Options options;
  if (const auto code = app::parse(quatfeat::apps::arguments(argc, argv), &options)) return *code;
  return app::run(options);
}
