"""Ground control station and mission planner for Crazyflie-class quadrotors."""

__version__ = "0.1.0"
