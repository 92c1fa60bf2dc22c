"""Layer 6, the limit surface (like OpenSubdiv's ``osd``/``bfr``): exact
evaluation (Stam), vertex tangents, bounds, regions, rays, selections and
adaptive tessellation, on top of the refiner."""
