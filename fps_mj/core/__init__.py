"""Core pieces of fps-mj that are independent of the engines: input errors, structure descriptions."""
