# Appendix, Table (c): the PAE window over {1, 2, 4, 8} s, GQS at 10 %; score runs once. A window must span an even
# number of frame steps at the embedding rate, so this sweep embeds at 16 Hz with 1 s kernels (the default 15 Hz
# and 2 s kernels do not fit a 1 s window).
run_dir: runs/sweep-window
corpus:
  source: {type: files, paths: [data/phuma/g1/], format: auto, source: phuma}
executor: {type: local}
score: {type: physics}
embed: {type: pae, rate_hz: 16, kernel_s: 1.0, window_s: 4.0}
select:
  gqs-10: {type: wfps, ratio: 0.1}
export:
  - {type: gmr_pkl, selection: gqs-10}
report: {}
sweep:
  embed.window_s: [1.0, 2.0, 4.0, 8.0]
