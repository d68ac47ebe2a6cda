"""The experiment protocol of the reproduction (report/REPORT.md) and what the
experiment, report and plotting scripts share:

  protocol    the experiments E0-E3 and their simulate flags, the controller
              settings by label, run and case names, the orbit rule, the
              lowest swing foot of a gait, the robustness searches
  runner      SimulationRunner: launches build/tools/simulate, its "map many
              simulations" step on Dask (DaskMap: a LocalCluster or a cluster)
  limits      the robustness limit search: coarse scan, then bisection
  robustness  the robustness analysis: push map over the step, torso range,
              basin slice, Floquet multipliers (tools/experiments/robustness.py)
  pd_readings the readings of §4.4's PD that pd_study.py measures, and their
              score against the paper's limits
  files       readers and atomic writers of the project's CSV and JSON files
  kinematics  the stick-figure kinematics of the 5-link biped
  labels      report and figure labels built from what each run recorded
  markdown    the report's tables
  cli         gflags-style command lines: one line naming a bad flag, exit 2

Scripts put tools/experiments on sys.path and import from here.
"""
