# @package terrain
# Paper: heights U(-0.05, 0.05) m on a 0.2 m grid plus a plane at z = 0. The heightfield
# covers the spawn grid plus `margin` metres each way (20 s at 1.6 m/s is 32 m).
name: uneven
friction: 10.0
restitution: 0.0
uneven: true
height_range: 0.05
grid: 0.2
margin: 35.0
seed: 0
clip_to_plane: true  # heights below the plane raised to it (see sim/terrain.py)
