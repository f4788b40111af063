"""motorvpp agents: the inspection-cell simulator, the scanner, the environment and the planners."""
