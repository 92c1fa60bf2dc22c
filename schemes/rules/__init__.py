"""Layer 2, scheme-independent rules (like OpenSubdiv's ``sdc/crease``): crease
sharpness and the shared vertex/edge mask builders, the 4-point rule along
creases, and the checks of the options every scheme shares."""
