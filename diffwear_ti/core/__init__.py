"""The ground floor: physical constants, declared table layouts, the error every check raises, atomic file writes,
arrays kept on disk between processes (array_cache), and the source look-up Taichi's decorators make (source_lookup)."""
