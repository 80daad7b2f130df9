"""Plain-PyTorch / numpy reference of SwinDePose (see ../README.md)."""
