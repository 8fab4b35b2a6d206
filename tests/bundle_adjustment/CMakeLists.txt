# Tests of src/bundle_adjustment and the quatfeat-bundle-adjust, quatfeat-ba-benchmark and
# quatfeat-ba-generate apps; suites are named BundleAdjustment*.
# The COLMAP model reader and writer (no Ceres needed).
if(TARGET quatfeat_colmap)
  quatfeat_add_test(quatfeat_colmap_test SOURCES colmap_model_test.cpp LIBS quatfeat_colmap)
endif()

if(NOT TARGET quatfeat_bundle_adjustment)
  return()
endif()
find_package(BZip2 REQUIRED)

quatfeat_add_test(quatfeat_bundle_adjustment_test
  SOURCES bal_problem_test.cpp benchmark_test.cpp bundle_adjuster_test.cpp camera_accuracy_test.cpp
          iteration_cost_test.cpp
          report_table_test.cpp stress_problem_test.cpp triangulate_test.cpp colmap_bal_test.cpp
          tangential_test.cpp
  LIBS quatfeat_bundle_adjustment BZip2::BZip2)

# The app's exit codes: bad files and flags give 2 and a message, the synthetic run 0.
if(TARGET quatfeat-bundle-adjust)
  set(expect sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
  set(app $<TARGET_FILE:quatfeat-bundle-adjust>)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
  foreach(case truncated bad_index non_finite)
    add_test(NAME BundleAdjustmentApp.MalformedFile_${case}
             COMMAND ${expect} 2 "${case}.txt:[0-9]+: " ${app} --quiet --bal ${data}/${case}.txt)
  endforeach()
  # A header announcing 97,776,461 cameras in an 89-byte file: a clear error naming the
  # file under a 4 GB address-space limit (it once aborted on std::bad_alloc). ulimit -v
  # and the sanitizers' shadow memory do not mix: not registered in sanitizer builds.
  if(NOT QUATFEAT_SANITIZE)
    add_test(NAME BundleAdjustmentApp.HugeCountsUnderMemoryLimit
             COMMAND ${expect} 2 "huge_counts.txt:[0-9]+: "
                     sh ${CMAKE_CURRENT_SOURCE_DIR}/memory_limit.sh 4000000
                     ${app} --quiet --bal ${data}/huge_counts.txt)
  endif()
  add_test(NAME BundleAdjustmentApp.MissingFile
           COMMAND ${expect} 2 "/nonexistent/x.txt: cannot open" ${app} --quiet --bal /nonexistent/x.txt)
  # --truth: the cameras scored, before and after; refused without --bal or when it does not fit.
  add_test(NAME BundleAdjustmentApp.TruthScoresTheCameras
           COMMAND ${expect} 0 "cameras vs truth: start +0.0000 deg \\(max 0.0000\\), centre 0.00e\\+00"
                   ${app} --quiet --bal ${PROJECT_SOURCE_DIR}/data/bal/dubrovnik-3-7-pre.txt.bz2
                   --truth ${PROJECT_SOURCE_DIR}/data/bal/dubrovnik-3-7-pre.txt.bz2
                   --max-iterations 3)
  add_test(NAME BundleAdjustmentApp.TruthNeedsBal
           COMMAND ${expect} 2 "--truth needs --bal" ${app} --quiet --truth x.txt)
  add_test(NAME BundleAdjustmentApp.TruthCameraCount
           COMMAND ${expect} 2 "problem-49-7776-pre.txt.bz2: the truth has 49 cameras, the problem 3"
                   ${app} --quiet --bal ${PROJECT_SOURCE_DIR}/data/bal/dubrovnik-3-7-pre.txt.bz2
                   --truth ${PROJECT_SOURCE_DIR}/data/bal/problem-49-7776-pre.txt.bz2)
  add_test(NAME BundleAdjustmentApp.OutOfRangeFlag
           COMMAND ${expect} 2 "threads" ${app} --threads 0)
  add_test(NAME BundleAdjustmentApp.NegativeToleranceRefused
           COMMAND ${expect} 2 "--parameter-tolerance" ${app} --parameter-tolerance -1e-8)
  add_test(NAME BundleAdjustmentApp.UnknownStructureSolver
           COMMAND ${expect} 2 "--structure-solver: bogus" ${app} --quiet --fix-cameras
                   --structure-solver bogus)
  # An output path in a missing folder is refused before the solve (exit 2, not 1 after it).
  add_test(NAME BundleAdjustmentApp.OutputFolderCheckedFirst
           COMMAND ${expect} 2 "--json: the folder /nonexistent does not exist" ${app} --quiet
                   --json /nonexistent/x.json)
  # The flags it shares with quatfeat-ba-benchmark show their defaults by name.
  add_test(NAME BundleAdjustmentApp.HelpShowsTypedDefaults
           COMMAND ${expect} 0 "--structure-solver TEXT:[^ ]*=per-point" ${app} --help)
  # COLMAP models (docs/colmap.md): adjusted and written back, refused with a reason.
  set(colmap ${PROJECT_SOURCE_DIR}/tests/data/colmap)
  add_test(NAME BundleAdjustmentApp.ColmapAdjustedAndWritten
           COMMAND ${expect} 0 "adjusted model written to" ${app} --quiet
                   --colmap ${colmap}/simple_radial/bin
                   --output ${CMAKE_CURRENT_BINARY_DIR}/colmap-adjusted --overwrite)
  add_test(NAME BundleAdjustmentApp.ColmapOutputIsTheInput
           COMMAND ${expect} 2 "is the input model; give --overwrite" ${app} --quiet
                   --colmap ${colmap}/radial/txt --output ${colmap}/radial/txt)
  add_test(NAME BundleAdjustmentApp.ColmapOpenCvIsAdjusted
           COMMAND ${expect} 0 "termination +CONVERGENCE" ${app} --quiet
                   --colmap ${colmap}/opencv/txt)
  add_test(NAME BundleAdjustmentApp.ColmapRigOfTwoCamerasRefusedByName
           COMMAND ${expect} 2 "rig [0-9]+ has 2 sensors" ${app} --quiet
                   --colmap ${colmap}/rig2/txt)
  add_test(NAME BundleAdjustmentApp.ColmapMissingModel
           COMMAND ${expect} 2 "/nonexistent: no COLMAP model" ${app} --quiet --colmap /nonexistent)
  add_test(NAME BundleAdjustmentApp.OutputNeedsColmap
           COMMAND ${expect} 2 "--output needs --colmap" ${app} --quiet --output x)
  # --output-bal: the adjusted problem, read back, has the cost the solve ended at.
  add_test(NAME BundleAdjustmentApp.OutputBalReadsBackAtTheFinalCost
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/output_bal_roundtrip.sh ${app}
                   ${CMAKE_CURRENT_BINARY_DIR}/output-bal)
  add_test(NAME BundleAdjustmentApp.OutputBalFolderCheckedFirst
           COMMAND ${expect} 2 "--output-bal: the folder /nonexistent does not exist" ${app}
                   --quiet --output-bal /nonexistent/x.txt)
  add_test(NAME BundleAdjustmentApp.SyntheticSolves
           COMMAND ${expect} 0 "termination +CONVERGENCE" ${app} --quiet --points quaternion
                   --synthetic-points 60 --max-iterations 30
                   --json ${CMAKE_CURRENT_BINARY_DIR}/synthetic.json)
endif()

# quatfeat-ba-benchmark: bad flags and files give 2 naming them, a tiny real run 0.
if(TARGET quatfeat-ba-benchmark)
  set(expect sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
  set(app $<TARGET_FILE:quatfeat-ba-benchmark>)
  set(sample ${PROJECT_SOURCE_DIR}/data/bal/dubrovnik-3-7-pre.txt.bz2)
  add_test(NAME BundleAdjustmentBenchmarkApp.ZeroSeeds
           COMMAND ${expect} 2 "--seeds" ${app} --bal ${sample} --seeds 0)
  add_test(NAME BundleAdjustmentBenchmarkApp.NegativeDepthFactor
           COMMAND ${expect} 2 "--perturb-depth" ${app} --bal ${sample} --perturb-depth -1)
  add_test(NAME BundleAdjustmentBenchmarkApp.UnknownPoints
           COMMAND ${expect} 2 "--points: bogus" ${app} --bal ${sample} --points bogus)
  add_test(NAME BundleAdjustmentBenchmarkApp.BadStructureFirst
           COMMAND ${expect} 2 "--structure-first: maybe" ${app} --bal ${sample}
                   --structure-first maybe)
  add_test(NAME BundleAdjustmentBenchmarkApp.BadHoldAtInfinity
           COMMAND ${expect} 2 "--hold-at-infinity: 1" ${app} --bal ${sample}
                   --hold-at-infinity 1)
  add_test(NAME BundleAdjustmentBenchmarkApp.MissingBal
           COMMAND ${expect} 2 "--bal is required" ${app} --seeds 1)
  add_test(NAME BundleAdjustmentBenchmarkApp.MalformedFile
           COMMAND ${expect} 2 "truncated.txt:[0-9]+: " ${app} --quiet
                   --bal ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.txt)
  add_test(NAME BundleAdjustmentBenchmarkApp.DubrovnikRuns
           COMMAND ${expect} 0 "dubrovnik-3-7-pre.txt.bz2 +structure +quaternion +10 +1 "
                   ${app} --quiet --bal ${sample} --points cartesian quaternion
                   --perturb-depth 1 10 --seeds 1 --max-iterations 20
                   --json ${CMAKE_CURRENT_BINARY_DIR}/ba_benchmark.json)
  # The switches reach the header line; the table's last column is the median wall time.
  add_test(NAME BundleAdjustmentBenchmarkApp.SwitchesOff
           COMMAND ${expect} 0
                   "cheirality enforce, structure-first off, bring-in-front off, repair off, hold-at-infinity off, keep-in-front off, loss huber$"
                   ${app} --quiet --bal ${sample} --points quaternion --perturb-depth 10
                   --seeds 1 --modes structure --max-iterations 5 --structure-first off
                   --bring-in-front off --repair off --hold-at-infinity off --keep-in-front off
                   --loss huber)
  add_test(NAME BundleAdjustmentBenchmarkApp.IterationCost
           COMMAND ${expect} 0 "^  dubrovnik-3-7-pre.txt.bz2 +quaternion +[0-9.e+-]+ +[0-9.]+ +[0-9]+/4 +[0-9.e+-]+ +[0-9.]+ +[0-9.e+-]+ +[0-9.]+$"
                   ${app} --quiet --bal ${sample} --points cartesian quaternion --perturb-depth 1
                   --modes structure --max-iterations 5 --iteration-cost 4
                   --iteration-repetitions 2)
  # --truth: one file per --bal file, with as many cameras; then the cameras are scored.
  add_test(NAME BundleAdjustmentBenchmarkApp.TruthFileCount
           COMMAND ${expect} 2 "--truth: 2 files for 1 --bal files"
                   ${app} --quiet --bal ${sample} --truth ${sample} ${sample})
  add_test(NAME BundleAdjustmentBenchmarkApp.TruthCameraCount
           COMMAND ${expect} 2 "problem-49-7776-pre.txt.bz2: the truth has 49 cameras, the problem 3"
                   ${app} --quiet --bal ${sample} --perturb-depth 1 --seeds 1
                   --truth ${PROJECT_SOURCE_DIR}/data/bal/problem-49-7776-pre.txt.bz2)
  add_test(NAME BundleAdjustmentBenchmarkApp.TruthScoresTheCameras
           COMMAND ${expect} 0 "^  cameras against the truth: rotation error [0-9.]+ deg .*; the start 0.0000 deg"
                   ${app} --quiet --bal ${sample} --truth ${sample} --points quaternion
                   --perturb-depth 1 --modes full --max-iterations 5)
  add_test(NAME BundleAdjustmentBenchmarkApp.IterationCostOutOfRange
           COMMAND ${expect} 2 "--iteration-cost"
                   ${app} --quiet --bal ${sample} --iteration-cost 5000)
  add_test(NAME BundleAdjustmentBenchmarkApp.MedianSecondsColumn
           COMMAND ${expect} 0 "^bal .* CPU s/it\\. +median s$"
                   ${app} --quiet --bal ${sample} --points quaternion --perturb-depth 1
                   --modes structure --max-iterations 5)
endif()

# quatfeat-ba-generate: a missing output folder is 2 before any work, a small run 0 with its
# table, and its file is a BAL problem quatfeat-bundle-adjust reads.
if(TARGET quatfeat-ba-generate)
  set(expect sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
  set(app $<TARGET_FILE:quatfeat-ba-generate>)
  add_test(NAME BundleAdjustmentGenerateApp.MissingFolder
           COMMAND ${expect} 2 "--output: the folder /nonexistent does not exist"
                   ${app} --output /nonexistent/gen.txt)
  add_test(NAME BundleAdjustmentGenerateApp.OutOfRangeOutliers
           COMMAND ${expect} 2 "--outliers" ${app} --output gen.txt --outliers 0.9)
  add_test(NAME BundleAdjustmentGenerateApp.SmallRun
           COMMAND ${expect} 0 "near a principal plane +[0-9]+ " ${app} --quiet --cameras 10
                   --points 200 --output ${CMAKE_CURRENT_BINARY_DIR}/generated.txt)
  if(TARGET quatfeat-bundle-adjust)
    add_test(NAME BundleAdjustmentGenerateApp.BundleAdjustReadsIt
             COMMAND ${expect} 0 "observations" $<TARGET_FILE:quatfeat-bundle-adjust> --quiet
                     --bal ${CMAKE_CURRENT_BINARY_DIR}/generated.txt --max-iterations 2)
    set_tests_properties(BundleAdjustmentGenerateApp.BundleAdjustReadsIt PROPERTIES
                         DEPENDS BundleAdjustmentGenerateApp.SmallRun)
  endif()
endif()
