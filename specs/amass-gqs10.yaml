# AMASS → G1 → GQS 10 % → TWIST2 (README's walk-through): the AMASS npz tree (SMPL+H or SMPL-X) is imported into a
# human store, retargeted to the G1 with whole-body IK, scored, embedded, selected at 10 % and exported for TWIST2.
run_dir: runs/amass-gqs10
corpus:
  source: {type: files, paths: [data/AMASS/], source: amass}
executor: {type: local}
retarget: {fps: 30}
score: {type: physics}
embed: {type: pae}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs-10, out: twist2}
report: {title: AMASS GQS 10 %}
