# Build a corpus from G1-native motion files (Unitree CSV, BeyondMimic/holosoma npz, PHUMA npy, GMR pkl).
# Check it with `limmt spec validate specs/g1-files.yaml`; `limmt spec schema` lists every key.
corpus:
  store: runs/g1-files/corpus.zarr
  source:
    type: files
    paths: [motions/]     # files and folders, searched recursively
    format: auto          # or one of `limmt plugins` formats
    source: lafan1        # dataset label stored with each clip
    split: train
executor:
  type: local             # or {type: dask, address: tcp://HOST:8786} for a Dask cluster
