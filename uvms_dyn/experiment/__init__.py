"""One experiment: scenario, references, building a run, the closed loop, the run record."""
