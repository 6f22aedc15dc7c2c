"""What a study produced: StudyResult and its schema, merging, labelled (xarray/NetCDF) form, acceptance limits,
where each variant stands, output folders."""
