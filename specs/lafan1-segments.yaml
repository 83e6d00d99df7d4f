# LaFAN1 as the paper uses it: Unitree's G1 retargets (CSV) cut into 576-frame clips at 30 fps before Stage I, so a
# bad stretch of a long take costs its own segment, not the whole take. Point corpus.source at the CSVs (Unitree's
# LAFAN1_Retargeting_Dataset, g1/); `keep_rule: window` also drops a segment whose worst 4 s window is below 90.
run_dir: runs/lafan1-segments
corpus:
  source: {type: files, paths: [data/lafan1_g1_csv/], format: unitree_csv, source: lafan1}
transform:
  - {type: segment, frames: 576}   # PHUMA's 4 s chunks: {type: segment, frames: 120}
score: {type: physics, keep_rule: window}
embed: {type: pae}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: beyondmimic_npz, selection: gqs-10}
report: {title: "LaFAN1 in 576-frame segments: GQS 10 %"}
