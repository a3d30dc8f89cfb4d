"""Orchestrator: the paper's experiments, its tables beside ours, figures and playback pages."""
