"""Closed-loop simulation on MuJoCo: the laws from their design options, the step rules, one run and a batch
of runs, the inputs (reference, pushes, noise), what the rig measures and the estimator, the record's columns
and sinks, the run summary and the linear twin. Built on ``controllers``, ``linear`` and ``model``.
"""
