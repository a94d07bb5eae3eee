"""MuJoCo as the second engine: the A1 from the same URDF, the same grounds, one MjData per robot."""
