# The default sweep launcher: joblib processes on this machine, two jobs at a time (set n_jobs=1 in the
# sweep so a job does not start fold processes of its own beside them)
defaults:
  - joblib

n_jobs: 2
