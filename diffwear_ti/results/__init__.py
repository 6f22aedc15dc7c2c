"""What a study produced: StudyResult and its schema, merging, labelled (xarray/NetCDF) form, acceptance limits, output folders and CSV tables."""
