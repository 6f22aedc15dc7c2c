"""The wheel and rail solved in float64 NumPy beside the Taichi engine, launching no kernel: one wheel's
quasi-static contact on a given rail (``contact_patch``), the contact models' response to roughness, and the
reference passages of one wheel and of several wheels on one track, the engine's oracles. They read the engine's
tables and NumPy twins (its contact row, track model and record layout), so they come after it."""
