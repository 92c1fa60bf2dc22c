"""Layer 3, topology refinement (like OpenSubdiv's ``vtr``): ``Level``, the split
patterns (quad, 1-to-4, √3 with flips, the dual construction), triangulation,
face-varying (UV) refinement and local limit refinement.  Knows no scheme by
name: the scheme objects are passed in."""
