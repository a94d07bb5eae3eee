# @package terrain
# Paper: flat plane, static and dynamic friction 10.0, restitution 0.0.
name: flat
friction: 10.0
restitution: 0.0
uneven: false
