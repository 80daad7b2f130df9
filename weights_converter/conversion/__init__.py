"""Checkpoint -> .vkpw conversion: the network tensors, input camera and surface samples."""
