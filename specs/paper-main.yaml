# Table 1 of the paper on AMASS: the full data, random 3 % of the raw set, the PHC filter, and GQS at 100 % (Stage I
# alone), 10 % and 3 %, each trained and evaluated with your tracker over 10 seeds.
#  - corpus: your AMASS tree (<dataset>/<subject>/<clip>.npz). Its import writes AMASS's official split (PHC's:
#    Transitions and SSM are test, HumanEva, HDM05, SFU and MoSh valid, the rest train), so there is no `split:` block;
#    add one ({test: 0.2}, with force: true) to hold out your own.
#  - mirror: the paper trains on AMASS and its mirrored copy; every mirrored clip keeps its original's split.
#  - selections choose among train clips only; `track` evaluates on the test clips Stage I keeps (mirrored included,
#    as the paper's ~140 test trajectories are), never on a training clip.
#  - phc: PHC publishes its AMASS exclusion list (a pickle of sequence names); put it at data/phc/amass_exclusion.pkl
#    and uncomment the row (a spec naming a list that is not there does not validate).
#  - track: replace the two commands with your Any2Track or TWIST2 trainer and evaluator (README: "The command
#    tracker"); {motion_dir} and {motion_yaml} hold the selection as TWIST2 / GMR pkl.
run_dir: runs/paper-main
corpus:
  source: {type: files, paths: [data/amass/], format: amass_npz, source: amass}
executor: {type: local}
retarget: {fps: 30}
transform:
  - {type: mirror}
score: {type: physics}
embed: {type: pae}
select:
  full: {type: all, candidates: all}                      # Any2Track / TWIST2: the full data, no Stage I
  random-3: {type: random, ratio: 0.03, candidates: all}  # +Random 3 %: uniformly from the raw set
  # phc: {type: all, candidates: all, exclude: {names_file: data/phc/amass_exclusion.pkl}}  # +PHC: its exclusions
  gqs-100: {type: all}                                    # +GQS 100 %: every clip Stage I keeps
  gqs-10: {type: wfps, ratio: 0.1}
  gqs-3: {type: wfps, ratio: 0.03}
track:
  type: command
  train: [python, trackers/train.py, "{motion_dir}", "{motion_yaml}", "{workdir}", "{seed}"]
  evaluate: [python, trackers/evaluate.py, "{train_dir}", "{test_dir}", "{test_yaml}", "{metrics}"]
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
report: {title: "Table 1 on AMASS: full data, random 3 %, PHC, GQS 100 %, 10 %, 3 %"}
