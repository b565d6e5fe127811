"""maglaunch environments: the physics core (``envs.physics``) and, on it, the tasks."""
