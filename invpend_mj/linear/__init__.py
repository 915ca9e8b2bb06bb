"""Linear models: the documents' analytic state spaces and transfer functions, a chain's Lagrangian model,
MuJoCo's linearisation about the upright equilibrium, and their comparison (``invpend validate``). Built on ``model``.
"""
