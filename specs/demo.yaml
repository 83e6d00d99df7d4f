# The embedded default: `limmt apply specs/demo.yaml`. A synthetic G1 corpus (7 behaviours, 30 % of the clips with
# one labelled artifact) goes through the whole pipeline: Stage I drops the artifacts, Stage II embeds the kept clips,
# Stage III selects with Global Weighted FPS at the Adaptive Ratio and at 10 %, the selections are exported for
# TWIST2 and BeyondMimic, and report.html shows what happened. Results go to runs/demo/; a second run only reports.
run_dir: runs/demo
corpus:
  source: {type: synthetic, clips: 400, seed: 0}
executor: {type: local}          # one worker per core; {type: dask, address: tcp://HOST:8786} for a cluster
score: {type: physics}           # the paper's weights and threshold (S_phy >= 90)
embed: {type: pae}               # Periodic Autoencoder, 4 s windows, k = 8 (D = 16)
select:
  auto: {type: wfps, ratio: auto}  # Adaptive Ratio Selection: r* = 0.5 (d_eff / D)^2
  ten: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: auto}         # TWIST2 / GMR pkl + motions.yaml
  - {type: beyondmimic_npz, selection: ten}  # BeyondMimic / holosoma npz at 50 fps
report: {title: limmt demo (synthetic corpus)}
