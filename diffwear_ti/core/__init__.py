"""The ground floor: physical constants, declared table layouts, the error every check raises, atomic file writes."""
