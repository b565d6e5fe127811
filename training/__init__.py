"""maglaunch training."""
