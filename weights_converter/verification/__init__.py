"""The reference against the engine: golden data, random checkpoints, verify.py, the PyTorch benchmark."""
