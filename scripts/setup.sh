#!/usr/bin/env bash
# Create a virtual environment (.venv) and install dasmr into it.
#
#   bash scripts/setup.sh            # CPU machine: CPU-only PyTorch wheel (lean, no CUDA libraries)
#   DASMR_GPU=1 bash scripts/setup.sh  # NVIDIA GPU: CUDA PyTorch from PyPI and CUDA JAX
#
# Training runs on JAX (sbx-rl); PyTorch comes only because stable-baselines3 imports it. A plain
# PyPI torch is a ~5 GB CUDA build, so on CPU machines the CPU wheel is installed first, from the
# PyTorch CPU index (TORCH_CPU_INDEX) or a local wheel directory that pip already knows of.
# DASMR_GPU defaults to 1 where nvidia-smi finds a GPU. PYTHON picks the interpreter (3.11: it is
# the newest CPython that PyBullet ships wheels for).
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3.11}
VENV=${VENV:-.venv}
TORCH_VERSION=${TORCH_VERSION:-2.13.0}
TORCH_CPU_INDEX=${TORCH_CPU_INDEX:-https://download.pytorch.org/whl/cpu}
if [ -z "${DASMR_GPU:-}" ]; then
  if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then DASMR_GPU=1; else DASMR_GPU=0; fi
fi

"$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || {
  echo "dasmr needs Python 3.11 (PyBullet has no wheels for newer versions); set PYTHON=..." >&2
  exit 1
}
"$PYTHON" -m venv "$VENV"
PIP=("$VENV/bin/python" -m pip install --retries 2)
if [ "$DASMR_GPU" = 1 ]; then
  echo "Installing dasmr for an NVIDIA GPU (CUDA PyTorch and JAX)"
  "${PIP[@]}" -e ".[cuda,dev]"
else
  echo "Installing dasmr for CPU (PyTorch $TORCH_VERSION CPU wheel)"
  "${PIP[@]}" --extra-index-url "$TORCH_CPU_INDEX" "torch==$TORCH_VERSION"
  "${PIP[@]}" -e ".[dev]"
fi
"$VENV/bin/python" -c "import torch, jax, pybullet, sbx, dasmr; print('dasmr', dasmr.__version__, '| torch', torch.__version__, '| jax', jax.__version__, jax.default_backend())"
