"""Robustness campaigns: many runs of one scenario over the uncertainty of the cart.

One module per job:
  spec      the campaign file (TOML): scenario, distributions, gains, runs, seed, criteria
  sampling  each run's seed and its parameter values, from the campaign's seed alone
  samples   a sample as the scenario and cart files `gyrocart sim` runs (and replays)
  runs      one run, in a worker: HIL (the unmodified firmware) or the model
  modelrun  the model-only run: the nonlinear plant with the firmware's fixed-point law
  cluster   the runs on a Dask cluster (a LocalCluster by default), results as they arrive
  store     the result table (CSV), written row by row, read back for --resume
  stats     success rate and its Wilson interval, distributions, worst cases, sensitivity
  plots     success against each parameter, failures in the plane of the two most influential
  robust    the gains and dither that maximize the success rate (model design --robust)
  cli       `gyrocart campaign`
docs/campaign.md describes the file and the outputs.
"""
