"""The built-in simulator: sites, rendering, robot kinematics."""
