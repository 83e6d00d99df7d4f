# Appendix, Table (d): the PAE's latent channels k over {4, 8, 16, 32} (D = 2k), GQS at 10 %; score runs once.
run_dir: runs/sweep-k
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae, channels: 8}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs-10}
report: {}
sweep:
  embed.channels: [4, 8, 16, 32]
