"""maglaunch agents."""
