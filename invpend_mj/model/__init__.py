"""The plant as MuJoCo holds it: loading a bundled model or an MJCF file under the MJCF policy, finding the
cart-pendulum or chain in it, its actuators and upright equilibrium, model variants, and ``Plant`` (a model ready to
run: addresses, state from qpos, limits, the force allocation). Imports only the package's base modules and
``documents``.
"""
