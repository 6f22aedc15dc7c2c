"""The questions an engineer asks of many runs: the acceptance envelope, the life of measured welds."""
