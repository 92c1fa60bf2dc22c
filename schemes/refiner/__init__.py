"""Layer 5, the refiner (like OpenSubdiv's ``far``): ``Refiner`` (refine once,
evaluate many), face prediction, and the rules by which point and corner data
ride along."""
