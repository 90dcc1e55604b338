"""Classical baseline: a Reeds-Shepp motion planner (OMPL) and a path tracker for the env."""
