"""The wear loop: variants on the grid, traffic per step, WearStudy and its History, checkpoints, progress."""
