"""Designs: a controller designed for a model on its analytic (or MuJoCo-linearised) model, beside its
document's printed gains (``laws``), and the design options by their flag names (``options``). Built on
``io`` (the root-locus figure), ``controllers``, ``linear`` and ``model``; ``analysis`` and ``app`` design through it.
"""
