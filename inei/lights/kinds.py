"""The kind codes of lights, defined once for every table and kernel.

The three lights of the local model come first (directional, point, spot), then the path
tracer's area lights, the emissive meshes and the lights at infinity.
"""
DIRECTIONAL, POINT, SPOT, RECT, DISK, SPHERE, MESH, UNIFORM_SKY, GRADIENT_SKY, SUN, ENVMAP = range(11)

LOCAL_KINDS = (DIRECTIONAL, POINT, SPOT)          # the lecture's lights
SHAPE_KINDS = (RECT, DISK, SPHERE)                # analytic shapes that rays can hit
INFINITE_KINDS = (UNIFORM_SKY, GRADIENT_SKY, SUN, ENVMAP)   # seen by rays that escape
