"""What a user writes: the parameter groups, the model options declared once, the bounds, the shipped parameter set,
the key tables."""
