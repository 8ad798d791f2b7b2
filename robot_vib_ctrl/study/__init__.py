"""Studies at scale: seeds x parameter sets, run as batches on local cores or on Ray."""
