"""Offline analysis of the skeleton's output: export, plots, comparison with a reference, correction.

- `track`: `PoseTrack` (poses over time as arrays) and `poses_from_session` (the real pipeline over a replay);
- `export`: BVH and pose CSV writers (and the CSV reader);
- `plots`: joint coordinates over time (paper Fig. 10) and raw sensor signals (matplotlib, lazily);
- `compare`: time and spatial alignment with a reference, per-joint RMSE, max error, jitter (paper §IV);
- `correction`: the back-propagation network of paper §III-C, Algorithm 1 (train, save, apply);
- `gestures`: custom gestures by DTW nearest neighbour with a rejection threshold (beyond the paper).

See docs/analysis.md.
"""
