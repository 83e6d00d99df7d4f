# Global WFPS against cluster-then-WFPS (20 k-means clusters, proportional), at the ratios of the paper's figure.
# Both read the same Stage I pool; each ratio is a run in its own sub-directory, and score and embed run once.
run_dir: runs/paper-cluster-vs-global
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae}
select:
  global: {type: wfps, ratio: 0.1}
  cluster: {type: cluster-wfps, ratio: 0.1, clusters: 20}
export:
  - {type: gmr_pkl, selection: global}
  - {type: gmr_pkl, selection: cluster}
report: {title: Global vs cluster-based selection}
sweep:
  select.global.ratio+select.cluster.ratio: [0.03, 0.1, 0.3]   # "+" sets both paths to each value
