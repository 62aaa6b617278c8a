"""The core of fps-mj: structures, ground motions, run specifications, results, errors. numpy only."""
