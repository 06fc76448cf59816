"""Motion planning (thesis 3.2-3.3): job ordering, routes around obstacles,
trajectory parametrisations (minimum-snap polynomials, Bezier, sinusoid, smoothed
points) and the plan pipeline that chains them."""
