"""maglaunch evaluation."""
