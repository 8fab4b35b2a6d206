// The flags quatfeat-bundle-adjust and quatfeat-ba-benchmark share, each written once with
// one help text: how the solves treat cheirality, the robust loss, Ceres' stopping tolerances and
// the threads. Bound to any options struct with those fields (SolveOptions, BenchmarkOptions),
// typed: the names come from the enums' tables (bundle_adjuster.hpp).
#pragma once

#include <limits>

#include <CLI/CLI.hpp>

#include "bundle_adjustment/bundle_adjuster.hpp"
#include "common/cli.hpp"

namespace quatfeat::bundle_adjustment {

template <typename Options>
void addSolveModeFlags(CLI::App& app, Options* o) {
  apps::addChoice(app, "--cheirality", &o->cheirality, cheiralityNames(), parseCheirality, toString,
                  "enforce: homogeneous and inverse-depth points stop at infinity instead of "
                  "passing through it to the far side of their cameras; ignore: unconstrained");
  apps::addOnOff(app, "--structure-first", &o->structure_first,
                 "before each solve, re-triangulate, sweep and refine every point with the "
                 "cameras as given, moving it where it ranks best without turning it behind a "
                 "camera that has it in front");
  apps::addOnOff(app, "--bring-in-front", &o->bring_in_front,
                 "with --structure-first on: a point behind a camera that observes it is moved "
                 "where it is in front of more of them when a candidate is, before lowering "
                 "its cost");
  apps::addOnOff(app, "--repair", &o->repair,
                 "joint solves of quaternion and inverse-depth points: when the solve ends, "
                 "refine every point alone with the cameras held and resume the solve if that "
                 "lowered the cost by more than 1e-5 of it (twice at most)");
  apps::addOnOff(app, "--keep-in-front", &o->keep_in_front,
                 "with --cheirality enforce and quaternion or inverse-depth points: no step may "
                 "put an observation that is in front of its camera at the start behind it");
  apps::addOnOff(app, "--hold-at-infinity", &o->hold_at_infinity,
                 "with --cheirality enforce and quaternion or inverse-depth points: hold points "
                 "at infinity while their cost pushes outward (the active set)");
  const double any = std::numeric_limits<double>::max();
  app.add_option("--function-tolerance", o->tolerances.function,
                 "stop when a step changes the cost by at most this fraction of it (Ceres; 0: "
                 "never)")
      ->check(apps::finiteRange(0.0, any))
      ->capture_default_str();
  app.add_option("--gradient-tolerance", o->tolerances.gradient,
                 "stop when the projected gradient's max norm is at most this (Ceres; 0: never)")
      ->check(apps::finiteRange(0.0, any))
      ->capture_default_str();
  app.add_option("--parameter-tolerance", o->tolerances.parameter,
                 "stop when a step is at most this fraction of the parameters' norm (Ceres; "
                 "0: never; far Cartesian points make that norm large)")
      ->check(apps::finiteRange(0.0, any))
      ->capture_default_str();
  app.add_option("--threads", o->threads, "Ceres threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--loss", o->loss, "robust loss (problems with outliers)")
      ->check(CLI::IsMember(lossNames()))
      ->capture_default_str();
  app.add_option("--loss-scale", o->loss_scale, "scale of the robust loss in pixels (> 0)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

}  // namespace quatfeat::bundle_adjustment
