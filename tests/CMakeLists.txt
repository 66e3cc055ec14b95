# Cross-cutting tests: plugin loading and rejection, pipeline, end-to-end.
