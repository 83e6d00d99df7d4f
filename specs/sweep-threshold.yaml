# Appendix, Table (a): the physics threshold S_phy over {80, 85, 90, 95, 99}, GQS at 10 %. Every stage depends on
# the threshold (it decides which clips the PAE trains on), so each value is a full run; ingest is shared.
run_dir: runs/sweep-threshold
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics, threshold: 90}
embed: {type: pae}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs-10}
report: {}
sweep:
  score.threshold: [80, 85, 90, 95, 99]
