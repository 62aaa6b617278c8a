"""The core of fps-mj: structures, motions, run specifications, results, errors (numpy)."""
