"""Training from rendered depth: scenes, labels, losses, validation, held-out test sets."""
