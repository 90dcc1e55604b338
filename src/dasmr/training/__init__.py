"""Training of DASMR policies with Stable Baselines JAX (CrossQ / SAC) and HER."""

import os

# Before JAX loads: on a GPU take memory as needed instead of 75 % of it up front.
os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
