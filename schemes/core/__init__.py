"""Layer 1, the ground: mesh arrays (``PolyMesh``), errors, topology (adjacency),
stencil tables, OBJ reading and writing, surface metrics.  Imports nothing
from the other layers."""
