"""Reports of a pipeline run: HTML assumption reports, JUnit XML and GitHub annotations for CI."""
