"""A small quadrotor drawn in the scene: a frame node with the body, four arms and
rotor discs as children, so moving the frame moves the vehicle (x configuration,
arm length from the parameter set, enlarged to be visible)."""

from __future__ import annotations

import numpy as np

from gcs.model import get_params


def add_vehicle_marker(scene, name: str, params="crazyflie2", color=(255, 170, 0), scale: float = 3.0, opacity=None):
    p = get_params(params)
    arm = p.arm * scale
    frame = scene.add_frame(name, show_axes=True, axes_length=arm * 1.2, axes_radius=arm * 0.04)
    scene.add_box(f"{name}/body", color=color, dimensions=(arm * 0.6, arm * 0.6, arm * 0.2), opacity=opacity)
    for i, angle in enumerate(np.deg2rad([-45, -135, 135, 45])):  # rotors 1..4 (2.9)
        c, s = np.cos(angle), np.sin(angle)
        scene.add_box(
            f"{name}/arm{i + 1}",
            color=color,
            dimensions=(arm, arm * 0.08, arm * 0.06),
            position=(c * arm / 2, s * arm / 2, 0.0),
            wxyz=(np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)),
            opacity=opacity,
        )
        scene.add_cylinder(
            f"{name}/rotor{i + 1}",
            radius=arm * 0.45,
            height=arm * 0.03,
            color=(60, 60, 60) if i in (0, 3) else (150, 150, 150),  # front rotors darker
            position=(c * arm, s * arm, arm * 0.08),
            wxyz=(np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0),  # cylinder axis y -> z
            opacity=opacity,
        )
    return frame
