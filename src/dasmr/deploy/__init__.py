"""Deployable policies: the deterministic actor alone, as numpy arrays or an ONNX graph.

:mod:`dasmr.deploy.numpy_policy` and :mod:`dasmr.deploy.onnx_policy` need neither JAX nor SBX;
:mod:`dasmr.deploy.export` (which reads an SBX model) does.
"""
