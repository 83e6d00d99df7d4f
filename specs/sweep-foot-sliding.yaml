# Appendix, Table (b): the foot-sliding contact height over {2, 5, 10} cm, GQS at 10 % (the paper's 0 cm, no foot
# counted as planted, is the same as leaving the term out: set its weight to 0 for that row).
run_dir: runs/sweep-foot-sliding
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs-10}
report: {}
sweep:
  score.terms.foot_sliding.contact_height: [0.02, 0.05, 0.10]
