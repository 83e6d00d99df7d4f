# The data-ratio curve: GQS from 1 % to 100 % of the kept clips. Score and embed run once; each ratio re-runs only
# its selection, export and report.
run_dir: runs/sweep-ratio
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae}
select:
  gqs: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs}
report: {}
sweep:
  select.gqs.ratio: [0.01, 0.03, 0.1, 0.3, 1.0]
