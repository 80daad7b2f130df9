"""The Python side of vkpose: checkpoint conversion, the PyTorch reference, verification
against the engine, and training (README.md in this directory)."""
import os

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the repository (tests/data, build/)
