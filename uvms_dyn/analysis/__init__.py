"""What a run shows: the exact split of H, the bound analysis, offline fits, figures."""
