# The component ablation of Table 3, all at 3 %: GQS without the physics filter, without sparsity (complexity only,
# alpha = 0), without complexity (plain FPS, alpha = 1), and the full method. Point corpus.source at your G1 motions.
run_dir: runs/paper-ablations
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae}
select:
  full: {type: wfps, ratio: 0.03}
  no-physics: {type: wfps, ratio: 0.03, physics_filter: false}
  no-sparsity: {type: complexity, ratio: 0.03}
  no-complexity: {type: fps, ratio: 0.03}
export:
  - {type: gmr_pkl, selection: full}
  - {type: gmr_pkl, selection: no-physics}
  - {type: gmr_pkl, selection: no-sparsity}
  - {type: gmr_pkl, selection: no-complexity}
report: {title: "Table 3: component ablation at 3 %"}
