"""The study: the only package that touches Optuna's storage.

store.py (trial identity, states, enqueue, claim, recover), storage.py (connections and
retries), sql.py (the few queries that must not read the whole study), records.py (a trial as
the rest of the sweeper sees it), lease.py (which driver holds which trial) and artifacts.py
(a trial's files in a local folder or an fsspec URL).
"""
