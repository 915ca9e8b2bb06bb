"""The applications: the command line (``invpend``), a run's scenario (design, run, log, twin, summary), the
design printout, progress on stderr, and ``reproduce`` (the documents' claims, figures and the report). The top
layer: nothing in the package imports it.
"""
