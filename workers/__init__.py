"""Worker processes: claim a job from the store, run `sim.jobs.run_job`, write the result."""
