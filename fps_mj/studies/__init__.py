"""Studies built on the engines: compare, validate, the paper comparison, sweeps."""
