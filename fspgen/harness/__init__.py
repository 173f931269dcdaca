"""The harness: exported controllers checked against the reference, timed, and run on MCUs."""
