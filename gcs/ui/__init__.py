"""The web UI (a Viser app): 3D scene and panels served to the browser."""
