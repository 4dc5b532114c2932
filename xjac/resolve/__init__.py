"""The planner: start, continuation, sampling, fold passages, the other methods' integration,
switching, requirement checks and the verdict. The one public entry point is `planner.plan`."""
