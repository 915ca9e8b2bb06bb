"""What is computed over many runs: the region of attraction and its certificate, interval arithmetic,
discretisation error estimates, grid sweeps and the backends that run their shards. Built on ``sim`` and ``io``.
"""
