"""Plain-PyTorch / numpy reference of SwinDePose (see ../NOTES.md)."""
