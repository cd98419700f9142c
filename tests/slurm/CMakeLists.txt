# A real one-node Slurm (scripts/slurm-local.sh): job arrays, a dependent job and cancellation, as
# parameter sweeps use them. Needs root and scripts/setup.sh's packages, and fails without them.
# Its cluster has its own folder and ports; the lock only keeps another copy of the test from
# running at once. It takes about 8 s on a 2-core machine.
add_test(NAME SlurmLocal.ArrayDependentJobAndCancel
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/local_cluster_test.sh
          ${PROJECT_SOURCE_DIR}/scripts/slurm-local.sh)
set_tests_properties(SlurmLocal.ArrayDependentJobAndCancel PROPERTIES
  LABELS slurm
  TIMEOUT 120
  RESOURCE_LOCK grainreel_slurm)

# grainreel sweep --slurm against the same kind of cluster: a task cancelled, the sweep resumed,
# and its sweep.csv equal to a local run's; the same sweep with three runs a task; a tradeoff
# through the cluster (about 70 s on 2 cores).
add_test(NAME SlurmSweep.CancelledTaskResumesToTheLocalResult
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_slurm_test.sh $<TARGET_FILE:grainreel>
          ${PROJECT_SOURCE_DIR}/scripts/slurm-local.sh ${PROJECT_SOURCE_DIR}/examples/paper/fig1b.toml)
set_tests_properties(SlurmSweep.CancelledTaskResumesToTheLocalResult PROPERTIES
  LABELS slurm
  TIMEOUT 600
  RESOURCE_LOCK grainreel_slurm)
