# Table 2 of the paper, the component ablation at 3 % on AMASS: GQS without the physics filter (the hard constraints
# only), without sparsity (complexity alone, alpha = 0), without complexity (plain FPS, alpha = 1), and the full
# method, each trained and evaluated with your tracker over 10 seeds. The corpus, split, mirror and tracker are those
# of paper-main.yaml (see its notes); point corpus.source at your AMASS tree and the commands at your tracker.
run_dir: runs/paper-ablations
corpus:
  source: {type: files, paths: [data/amass/], format: amass_npz, source: amass}
executor: {type: local}
retarget: {fps: 30}
transform:
  - {type: mirror}
score: {type: physics}
embed: {type: pae}
select:
  full: {type: wfps, ratio: 0.03}
  no-physics: {type: wfps, ratio: 0.03, candidates: valid}  # the hard constraints only
  no-sparsity: {type: complexity, ratio: 0.03}
  no-complexity: {type: fps, ratio: 0.03}
track:
  type: command
  train: [python, trackers/train.py, "{motion_dir}", "{motion_yaml}", "{workdir}", "{seed}"]
  evaluate: [python, trackers/evaluate.py, "{train_dir}", "{test_dir}", "{test_yaml}", "{metrics}"]
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
report: {title: "Table 2 on AMASS: component ablation at 3 %"}
