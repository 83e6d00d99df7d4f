# The paper's main comparison (Table 1): GQS at 3 %, 10 % and 100 % (physics filter only) against random 3 %, each
# exported for TWIST2. Point corpus.source at your G1 motions: PHUMA's G1 npy files, GMR pkl retargets of AMASS,
# BeyondMimic/holosoma npz or Unitree CSV (`limmt plugins` lists the formats).
run_dir: runs/paper-main
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae}
select:
  gqs-3: {type: wfps, ratio: 0.03}
  gqs-10: {type: wfps, ratio: 0.1}
  gqs-100: {type: all}             # every clip Stage I keeps: physics filtering alone
  random-3: {type: random, ratio: 0.03, physics_filter: false}
export:
  - {type: gmr_pkl, selection: gqs-3}
  - {type: gmr_pkl, selection: gqs-10}
  - {type: gmr_pkl, selection: gqs-100}
  - {type: gmr_pkl, selection: random-3}
report: {title: "GQS: 3 %, 10 %, 100 % and random 3 %"}
